# libFuzzer targets for every parser that reads what a user or a bus hands us.
# Built only in the fuzz preset (clang, -fsanitize=fuzzer with ASan and UBSan):
# `./cmake/mpcal.sh fuzz [SECONDS]` builds them and runs each for SECONDS from
# its seed corpus (README.md here).
if(NOT CMAKE_C_COMPILER_ID STREQUAL "Clang" OR NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "MPCAL_FUZZ needs clang (libFuzzer): use the fuzz preset")
endif()

function(mpcal_fuzz_target name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_property(GLOBAL APPEND PROPERTY MPCAL_FUZZ_TARGETS ${name})
endfunction()

mpcal_fuzz_target(fuzz_candump SOURCES fuzz_candump.c LIBS mpcal_formats)
mpcal_fuzz_target(fuzz_can_frames SOURCES fuzz_can_frames.c LIBS mpcal_formats)
mpcal_fuzz_target(fuzz_recording SOURCES fuzz_recording.c LIBS mpcal_formats)
mpcal_fuzz_target(fuzz_spitrace SOURCES fuzz_spitrace.c LIBS mpcal_spitrace)
mpcal_fuzz_target(fuzz_scenario SOURCES fuzz_scenario.c LIBS mpcal_emu)
mpcal_fuzz_target(fuzz_config SOURCES fuzz_config.c LIBS adisd_core)
mpcal_fuzz_target(fuzz_calib_adisd SOURCES fuzz_calib_adisd.c LIBS adisd_core)
if(TARGET mpcal_core)
  mpcal_fuzz_target(fuzz_text SOURCES fuzz_text.cpp LIBS mpcal_core)
  mpcal_fuzz_target(fuzz_calib_mpcal SOURCES fuzz_calib_mpcal.cpp LIBS mpcal_core)
  mpcal_fuzz_target(fuzz_calib_differential SOURCES fuzz_calib_differential.cpp
                    LIBS mpcal_core adisd_core)
endif()

get_property(_targets GLOBAL PROPERTY MPCAL_FUZZ_TARGETS)
add_custom_target(fuzz_all DEPENDS ${_targets})
