# Benchmark programs (build targets, not tests), one folder per part of the
# product; each binary lands in the same folder of the build tree
# (build/<preset>/tests/bench/<part>/). What each measures and the exact commands:
# README.md here.

# mpcal_add_benchmark(PART NAME SOURCES a.c ... LIBS lib ...)
function(mpcal_add_benchmark part name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/${part})
endfunction()

# The instruction-counting qemu-user plugin behind every aarch64/armhf benchmark
# figure (valgrind cannot run foreign binaries; Debian's qemu-user ships no
# plugins). It runs on the build machine: native builds only.
if(NOT CMAKE_CROSSCOMPILING)
  add_library(mpcal_qemu_insn MODULE qemu_insn_count.c)
  set_target_properties(mpcal_qemu_insn PROPERTIES C_VISIBILITY_PRESET hidden)
endif()

mpcal_add_benchmark(emulator emu_bench SOURCES emulator/bench_emu.c LIBS mpcal_emu)
mpcal_add_benchmark(formats bench_formats SOURCES formats/bench_formats.c LIBS mpcal_formats)

if(MPCAL_BUILD_FIRMWARE)
  mpcal_add_benchmark(firmware bench_sample_path SOURCES firmware/bench_sample_path.c LIBS adisd_core)
  target_compile_definitions(bench_sample_path PRIVATE
    ADISD_BENCH_SCENARIO="${PROJECT_SOURCE_DIR}/common/scenarios/paper39.scn")
  mpcal_add_benchmark(firmware bench_resampler SOURCES firmware/bench_resampler.c LIBS adisd_core)

  mpcal_add_benchmark(kalman bench_kf_fixed SOURCES kalman/bench_kf_fixed.c LIBS mpcal_kf_fixed)
  mpcal_add_benchmark(kalman bench_kf_float SOURCES kalman/bench_kf_float.c LIBS mpcal_kf_float)
endif()

if(MPCAL_BUILD_HOST)
  mpcal_add_benchmark(kalman bench_kf_reference SOURCES kalman/bench_kf_reference.cpp
                      LIBS mpcal_kf_reference)
  # The fit's own benchmark uses the test sessions' generator (tests/host/synth.hpp),
  # and so does the writer of the session the whole-process figures run on.
  mpcal_add_benchmark(host mpcal_bench_fit SOURCES host/bench_fit.cpp LIBS mpcal_core)
  mpcal_add_benchmark(host mpcal_make_session SOURCES host/make_session.cpp LIBS mpcal_core)
  mpcal_add_benchmark(host mpcal_bench_read_text SOURCES host/bench_read_text.cpp LIBS mpcal_core)
  target_include_directories(mpcal_bench_fit PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)
  target_include_directories(mpcal_make_session PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)
  # Sessions of any length in each input format, written sample by sample.
  mpcal_add_benchmark(host mpcal_make_long_session SOURCES host/make_long_session.cpp
                      LIBS mpcal_core mpcal_formats)
  target_include_directories(mpcal_make_long_session PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)
  # The session of the gyro-from-motions benchmark against imu_tk, and both results'
  # errors against its truth.
  mpcal_add_benchmark(host mpcal_imutk_session SOURCES host/imutk_session.cpp LIBS mpcal_core)
  target_include_directories(mpcal_imutk_session PRIVATE ${PROJECT_SOURCE_DIR}/tests/host)
endif()
