# Tests of the fixed-point helpers and the static-case Kalman filter.
# Fixed-point-only tests need no Eigen and run in the cross builds (qemu);
# the comparisons with the double reference need the host library.
mpcal_add_gtest(test_fixed_point SOURCES test_fixed_point.cpp LIBS mpcal_common_headers)

if(NOT MPCAL_BUILD_FIRMWARE)
  return()
endif()

mpcal_add_gtest(test_kf_fixed
  SOURCES test_kf_fixed.cpp
  LIBS mpcal_kf_fixed mpcal_kf_float)
target_compile_options(test_kf_fixed PRIVATE -O2)

if(NOT MPCAL_BUILD_HOST)
  return()
endif()

mpcal_add_gtest(test_kf_reference
  SOURCES test_kf_reference.cpp
  LIBS mpcal_kf_reference mpcal_kf_fixed mpcal_kf_float)
# the reference runs hundreds of thousands of steps: optimise even in Debug
target_compile_options(test_kf_reference PRIVATE -O2)

# 17 million steps: the filter source is compiled into the test with -O2 so
# that the run takes seconds in any build type.
mpcal_add_gtest(test_kf_long
  SOURCES test_kf_long.cpp ${PROJECT_SOURCE_DIR}/firmware/kalman/kf_fixed.c
  LIBS mpcal_kf_reference
  LABELS long
  TIMEOUT 600)
target_include_directories(test_kf_long PRIVATE ${PROJECT_SOURCE_DIR}/firmware/kalman/include)
target_compile_options(test_kf_long PRIVATE -O2)
# It checks precision over a day, not memory safety: in the sanitizer build it
# is not instrumented (10x faster); every other kalman test runs the same code
# instrumented.
if(MPCAL_SANITIZE)
  target_compile_options(test_kf_long PRIVATE -fno-sanitize=address,undefined)
endif()

# The emulator's static9000 scenario through the reference and the fixed-point filter.
mpcal_add_gtest(test_kf_emulator
  SOURCES test_kf_emulator.cpp
  LIBS mpcal_kf_reference mpcal_kf_fixed mpcal_emu)
target_compile_options(test_kf_emulator PRIVATE -O2)
