# The whole chain as a user runs it: emulator -> adisd -> candump log -> mpcal fit
# -> calibration file -> adisd applying it -> calibrated stream -> mpcal check.
# It needs both halves: a build without the host tool (the cross builds) has no chain.
if(NOT (MPCAL_BUILD_FIRMWARE AND MPCAL_BUILD_HOST))
  return()
endif()
mpcal_add_gtest(test_chain SOURCES test_chain.cpp LIBS nlohmann_json::nlohmann_json LABELS chain e2e long)
target_compile_definitions(test_chain PRIVATE
  ADISD_EXE="$<TARGET_FILE:adisd>" MPCAL_EXE="$<TARGET_FILE:mpcal>" ADIS_EMU_EXE="$<TARGET_FILE:adis-emu>")
add_dependencies(test_chain adisd mpcal adis-emu)

mpcal_add_gtest(test_torn_logs SOURCES test_torn_logs.cpp LIBS mpcal_core LABELS chain host long)
target_compile_definitions(test_torn_logs PRIVATE
  ADISD_EXE="$<TARGET_FILE:adisd>" MPCAL_EXE="$<TARGET_FILE:mpcal>")
add_dependencies(test_torn_logs adisd mpcal)

mpcal_add_gtest(test_noise_chain SOURCES test_noise_chain.cpp LIBS nlohmann_json::nlohmann_json LABELS chain host long)
target_compile_definitions(test_noise_chain PRIVATE
  ADISD_EXE="$<TARGET_FILE:adisd>" MPCAL_EXE="$<TARGET_FILE:mpcal>")
add_dependencies(test_noise_chain adisd mpcal)
# The reported sigma under the emulated unit's bias instability, 1500 seeds (200 for the drift) through adisd
# per case (about 0.33 s of CPU a seed on paper39).
mpcal_add_gtest(test_noise_montecarlo SOURCES test_noise_montecarlo.cpp LIBS mpcal_core mpcal_emu
                LABELS chain montecarlo long TIMEOUT 3600)
target_include_directories(test_noise_montecarlo PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)
target_compile_definitions(test_noise_montecarlo PRIVATE ADISD_EXE="$<TARGET_FILE:adisd>")
target_compile_options(test_noise_montecarlo PRIVATE ${MPCAL_HOST_DEBUG_OPT})
add_dependencies(test_noise_montecarlo adisd)

# mpcal capture's guided screen under tmux on the paper's session replayed at 20x, and
# its last suggestion checked by the fit (about 40 s).
mpcal_add_gtest(test_capture_tmux SOURCES test_capture_tmux.cpp LIBS nlohmann_json::nlohmann_json
                LABELS chain host long)
target_compile_definitions(test_capture_tmux PRIVATE
  ADISD_EXE="$<TARGET_FILE:adisd>" MPCAL_EXE="$<TARGET_FILE:mpcal>")
add_dependencies(test_capture_tmux adisd mpcal)

# The gyro from the motions between poses and from known-angle turns, 200 seeds
# through adisd per scenario (about 0.3 s a seed).
mpcal_add_gtest(test_gyro_montecarlo SOURCES test_gyro_montecarlo.cpp LIBS mpcal_core mpcal_emu
                LABELS chain montecarlo long TIMEOUT 1500)
target_include_directories(test_gyro_montecarlo PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)
target_compile_definitions(test_gyro_montecarlo PRIVATE ADISD_EXE="$<TARGET_FILE:adisd>")
target_compile_options(test_gyro_montecarlo PRIVATE ${MPCAL_HOST_DEBUG_OPT})
add_dependencies(test_gyro_montecarlo adisd)

# The gyro from the motions through adisd, and imu_tk's two-file layout in counts.
mpcal_add_gtest(test_gyro_chain SOURCES test_gyro_chain.cpp LIBS mpcal_core mpcal_emu nlohmann_json::nlohmann_json
                LABELS chain host long)
target_include_directories(test_gyro_chain PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)
target_compile_definitions(test_gyro_chain PRIVATE
  ADISD_EXE="$<TARGET_FILE:adisd>" MPCAL_EXE="$<TARGET_FILE:mpcal>")
add_dependencies(test_gyro_chain adisd mpcal)

# The temperature model through adisd: calibrate on the ramp, apply at other ambients.
mpcal_add_gtest(test_temperature_chain SOURCES test_temperature_chain.cpp
                LIBS mpcal_core nlohmann_json::nlohmann_json LABELS chain host long)
target_compile_definitions(test_temperature_chain PRIVATE
  ADISD_EXE="$<TARGET_FILE:adisd>" MPCAL_EXE="$<TARGET_FILE:mpcal>")
add_dependencies(test_temperature_chain adisd mpcal)
