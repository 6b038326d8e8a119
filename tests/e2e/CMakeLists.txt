# End-to-end: the adisd executable on the emulator (the paper's 39-position
# session) writes a candump -l log and a native recording; both are decoded
# with the shared formats library and compared.
if(NOT MPCAL_BUILD_FIRMWARE)
  return()
endif()
mpcal_add_gtest(adisd_e2e_tests
  SOURCES test_e2e_paper39.cpp test_e2e_signals.cpp test_e2e_disk_full.cpp
  LIBS mpcal_formats
  LABELS e2e firmware)
# Cross builds run the test under qemu-user; the adisd it starts needs the same
# emulator in front (binfmt_misc is not registered on the CI machines): it is
# prefixed with MPCAL_TEST_LAUNCHER (cmake/MpcalTesting.cmake).
target_compile_definitions(adisd_e2e_tests PRIVATE ADISD_EXE="$<TARGET_FILE:adisd>")
add_dependencies(adisd_e2e_tests adisd)
