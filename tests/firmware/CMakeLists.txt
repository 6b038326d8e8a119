# adisd tests: unit tests of the HAL/driver/processing modules, replays of the
# recorded SPI traces in tests/data through the whole daemon, and injected
# faults on the emulator. All run without kernel CAN/GPIO/SPI support.
if(NOT TARGET adisd_core)
  return()
endif()

mpcal_add_gtest(adisd_unit_tests
  SOURCES test_resampler.cpp test_calib.cpp test_config.cpp test_spidev.cpp test_driver.cpp
  LIBS adisd_core
  LABELS firmware)

mpcal_add_gtest(adisd_daemon_tests
  SOURCES test_daemon.cpp test_replay.cpp
  LIBS adisd_core
  LABELS firmware)
