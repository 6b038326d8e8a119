# Tests of mpcal_core and the mpcal command line (host builds only).
if(NOT MPCAL_BUILD_HOST)
  return()
endif()

mpcal_add_gtest(mpcal_host_model SOURCES test_model.cpp LIBS mpcal_core LABELS host)
target_compile_options(mpcal_host_model PRIVATE ${MPCAL_HOST_DEBUG_OPT})

mpcal_add_gtest(mpcal_host_montecarlo SOURCES test_montecarlo.cpp LIBS mpcal_core LABELS host)
target_compile_options(mpcal_host_montecarlo PRIVATE ${MPCAL_HOST_DEBUG_OPT})

mpcal_add_gtest(mpcal_host_input SOURCES test_input.cpp LIBS mpcal_core LABELS host)
mpcal_add_gtest(mpcal_host_collector SOURCES test_collector.cpp LIBS mpcal_core LABELS host)
mpcal_add_gtest(mpcal_host_block_pool SOURCES test_block_pool.cpp LIBS mpcal_core LABELS host)
mpcal_add_gtest(mpcal_host_sample_pipe SOURCES test_sample_pipe.cpp LIBS mpcal_core mpcal_formats LABELS host)

mpcal_add_gtest(mpcal_host_emulator SOURCES test_emulator.cpp LIBS mpcal_core mpcal_emu LABELS host long)
target_compile_options(mpcal_host_emulator PRIVATE ${MPCAL_HOST_DEBUG_OPT})

# The common export layouts written from emulator sessions, fitted through mpcal.
mpcal_add_gtest(mpcal_host_layouts SOURCES test_layouts.cpp LIBS mpcal_core mpcal_emu LABELS host)
target_compile_definitions(mpcal_host_layouts PRIVATE MPCAL_EXE="$<TARGET_FILE:mpcal>")
add_dependencies(mpcal_host_layouts mpcal)

mpcal_add_gtest(mpcal_host_cli SOURCES test_cli.cpp LIBS mpcal_core LABELS host)
target_compile_definitions(mpcal_host_cli PRIVATE MPCAL_EXE="$<TARGET_FILE:mpcal>")
target_compile_options(mpcal_host_cli PRIVATE ${MPCAL_HOST_DEBUG_OPT})
add_dependencies(mpcal_host_cli mpcal)

# mpcal's calibration reader and the calibration grammar (common/formats/README.md).
mpcal_add_gtest(mpcal_host_calibration SOURCES test_calibration.cpp LIBS mpcal_core LABELS host)
# Both calibration readers on the same inputs: adisd's (adisd_core) and mpcal's.
if(TARGET adisd_core)
  mpcal_add_gtest(mpcal_host_calib_differential SOURCES test_calib_differential.cpp
                  LIBS mpcal_core adisd_core LABELS host)
endif()

# The noise measurement: Allan deviation, its fit, noise.json and Kalibr's yaml.
mpcal_add_gtest(mpcal_host_noise SOURCES test_noise.cpp LIBS mpcal_core LABELS host)
target_compile_options(mpcal_host_noise PRIVATE ${MPCAL_HOST_DEBUG_OPT})
target_compile_definitions(mpcal_host_noise PRIVATE MPCAL_EXE="$<TARGET_FILE:mpcal>")
add_dependencies(mpcal_host_noise mpcal)
mpcal_add_gtest(mpcal_host_noise_emu SOURCES test_noise_emu.cpp LIBS mpcal_core mpcal_emu LABELS host long)
target_compile_options(mpcal_host_noise_emu PRIVATE ${MPCAL_HOST_DEBUG_OPT})

# The calibration reports in headless Chromium (Debian's chromium, in the test
# packages of cmake/mpcal.sh): every chart drawn, no error, nothing loaded from
# elsewhere; screenshots kept in tests/host/report/.
mpcal_add_program_test(mpcal_report_browser
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/report/report_browser.sh $<TARGET_FILE:adisd>
          $<TARGET_FILE:mpcal> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/report
  TIMEOUT 600 LABELS host browser)

# The drift budget against eq. 3 evaluated by hand.
mpcal_add_gtest(mpcal_host_drift SOURCES test_drift_budget.cpp LIBS mpcal_core LABELS host)

# The guided capture's logic: the detector's live state, the verdicts, the sigma if the
# session ended now, the suggestion and "done".
mpcal_add_gtest(mpcal_host_capture_guide SOURCES test_capture_guide.cpp LIBS mpcal_core LABELS host)
target_compile_options(mpcal_host_capture_guide PRIVATE ${MPCAL_HOST_DEBUG_OPT})

# The gyro from the motions between poses and from known-angle turns.
mpcal_add_gtest(mpcal_host_gyro_motion SOURCES test_gyro_motion.cpp LIBS mpcal_core mpcal_emu LABELS host)
target_compile_options(mpcal_host_gyro_motion PRIVATE ${MPCAL_HOST_DEBUG_OPT})

# The temperature model: the joint fit on synthetic poses, the file's block, the
# warm-up; and its Monte Carlo over 1500 seeds of the ramp scenario (in-process).
mpcal_add_gtest(mpcal_host_temperature SOURCES test_temperature.cpp LIBS mpcal_core LABELS host)
mpcal_add_gtest(mpcal_host_temperature_montecarlo SOURCES test_temperature_montecarlo.cpp
                LIBS mpcal_core mpcal_emu LABELS host montecarlo long TIMEOUT 3600)
# The gyro scale's temperature coefficients from the ramp's motions; their Monte Carlo
# with the gyro bias's over 200 seeds of the ramp, the bound computed in the test, and
# under the bias instability.
mpcal_add_gtest(mpcal_host_gyro_temperature SOURCES test_gyro_temperature.cpp
                LIBS mpcal_core mpcal_emu LABELS host)
mpcal_add_gtest(mpcal_host_gyro_temperature_montecarlo SOURCES test_gyro_temperature_montecarlo.cpp
                LIBS mpcal_core mpcal_emu LABELS host montecarlo long TIMEOUT 1800)
