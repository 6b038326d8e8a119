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

# The instruction-counting qemu-user plugin runs on the build machine: build
# it in native builds only and point qemu of the cross build at it.
if(NOT CMAKE_CROSSCOMPILING)
  add_library(kf_qemu_insn MODULE qemu_insn_count.c)
  set_target_properties(kf_qemu_insn PROPERTIES C_VISIBILITY_PRESET hidden)
endif()
