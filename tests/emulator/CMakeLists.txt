# Emulator conformance, physics statistics, scenario parser and SPI trace tests.
set(_emu_tests conformance scenario physics spitrace)
foreach(t ${_emu_tests})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.cpp)
    mpcal_add_gtest(emu_${t}_test SOURCES test_${t}.cpp LIBS mpcal_emu mpcal_spitrace LABELS emulator)
  endif()
endforeach()

# The speed benchmark (not a test): emulated samples per CPU second.
add_executable(emu_bench bench_emu.c)
target_link_libraries(emu_bench PRIVATE mpcal_emu)
