# Benchmark programs (build targets, not tests): instructions per update under
# callgrind (x86-64) or qemu-user with an instruction-counting plugin (cross
# builds). Commands and figures: firmware/kalman/README.md.
add_executable(bench_kf_fixed bench_kf_fixed.c)
target_link_libraries(bench_kf_fixed PRIVATE mpcal_kf_fixed)
add_executable(bench_kf_float bench_kf_float.c)
target_link_libraries(bench_kf_float PRIVATE mpcal_kf_float)
if(TARGET mpcal_kf_reference)
  add_executable(bench_kf_reference bench_kf_reference.cpp)
  target_link_libraries(bench_kf_reference PRIVATE mpcal_kf_reference)
endif()

# qemu-user instruction counts use the plugin of tests/bench (mpcal_qemu_insn).
