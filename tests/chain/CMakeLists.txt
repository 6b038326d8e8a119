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
