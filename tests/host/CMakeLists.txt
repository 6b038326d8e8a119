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

mpcal_add_gtest(mpcal_host_emulator SOURCES test_emulator.cpp LIBS mpcal_core mpcal_emu LABELS host long)
target_compile_options(mpcal_host_emulator PRIVATE ${MPCAL_HOST_DEBUG_OPT})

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
