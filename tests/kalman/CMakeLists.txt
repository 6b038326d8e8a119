# Tests of the fixed-point helpers and the static-case Kalman filter.
# Fixed-point-only tests need no Eigen and run in the cross builds (qemu);
# the comparisons with the double reference need the host library.
if(TARGET mpcal_kf_reference AND TARGET mpcal_kf_fixed)
  mpcal_add_gtest(test_kf_reference
    SOURCES test_kf_reference.cpp
    LIBS mpcal_kf_reference mpcal_kf_fixed mpcal_kf_float)
  # the reference runs hundreds of thousands of steps: optimise even in Debug
  target_compile_options(test_kf_reference PRIVATE -O2)
endif()
