# The instruction-counting qemu-user plugin behind every aarch64/armhf benchmark
# figure (valgrind cannot run foreign binaries; Debian's qemu-user ships no
# plugins). It runs on the build machine: native builds only.
if(NOT CMAKE_CROSSCOMPILING)
  add_library(mpcal_qemu_insn MODULE qemu_insn_count.c)
  set_target_properties(mpcal_qemu_insn PROPERTIES C_VISIBILITY_PRESET hidden)
endif()
