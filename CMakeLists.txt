cmake_minimum_required(VERSION 3.25)
project(mpcal VERSION 0.1.0
        DESCRIPTION "Multi-position calibration of the ADIS16350 MEMS IMU"
        HOMEPAGE_URL "https://github.com/mpcal/mpcal"
        LANGUAGES C CXX)

# The firmware (adisd, the emulator, the fixed-point filter) is C11 and needs no
# Eigen and no C++ runtime on the board; the host tool is C++17 with Eigen.
if(CMAKE_CROSSCOMPILING)
  set(_mpcal_host_default OFF)
else()
  set(_mpcal_host_default ON)
endif()
option(MPCAL_BUILD_FIRMWARE "Build adisd, the emulator and the firmware libraries" ON)
option(MPCAL_BUILD_HOST "Build the mpcal host tool (needs Eigen, nlohmann-json, CLI11, fast_float)" ${_mpcal_host_default})
option(MPCAL_BUILD_TESTS "Build the tests" ON)
option(MPCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MPCAL_VM_TESTS "Register the qemu VM integration tests (tests/vm)" ON)
option(MPCAL_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; the fuzz preset)" OFF)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(MpcalWarnings)
include(MpcalDependencies)
include(MpcalTesting)

if(MPCAL_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(common)
if(MPCAL_BUILD_FIRMWARE)
  add_subdirectory(firmware)
endif()
if(MPCAL_BUILD_HOST)
  add_subdirectory(host)
endif()
if(MPCAL_BUILD_TESTS)
  add_subdirectory(tests)
endif()

include(MpcalPackaging)
