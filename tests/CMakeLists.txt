# Every test runs under ctest. Tests that need kernel features this machine
# lacks (CAN, gpio-sim, spidev) exit with 77 and are reported as skipped.
set(MPCAL_TEST_SKIP_CODE 77)
set(MPCAL_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/data)

foreach(area foundation emulator formats firmware kalman host e2e chain vm bench)
  add_subdirectory(${area})
endforeach()
if(MPCAL_FUZZ)
  add_subdirectory(fuzz)
endif()
