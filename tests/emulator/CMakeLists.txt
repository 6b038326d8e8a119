# Datasheet conformance, by subject, in one test program.
mpcal_add_gtest(emu_conformance_test
  SOURCES test_conformance_registers.cpp test_conformance_timing.cpp
          test_conformance_outputs.cpp test_conformance_commands.cpp
          test_conformance_device.cpp
  LIBS mpcal_emu mpcal_spitrace LABELS emulator)

# Physics statistics, scenario parser and SPI trace tests.
set(_emu_tests scenario physics spitrace)
foreach(t ${_emu_tests})
  mpcal_add_gtest(emu_${t}_test SOURCES test_${t}.cpp LIBS mpcal_emu mpcal_spitrace LABELS emulator)
endforeach()

# The adis-emu tool: every shipped scenario parses and runs; a bad one is
# reported with file:line.
foreach(scn paper39 six_position rate_plate static9000 warmup faults)
  mpcal_add_program_test(emu_tool_check_${scn}
    COMMAND adis-emu --check ${PROJECT_SOURCE_DIR}/common/scenarios/${scn}.scn
    LABELS emulator)
endforeach()
mpcal_add_program_test(emu_tool_run_static9000
  COMMAND adis-emu -s 3 -o ${CMAKE_CURRENT_BINARY_DIR}/static9000.csv
          -t ${CMAKE_CURRENT_BINARY_DIR}/static9000.truth.json
          ${PROJECT_SOURCE_DIR}/common/scenarios/static9000.scn
  LABELS emulator)
set_tests_properties(emu_tool_run_static9000 PROPERTIES
  PASS_REGULAR_EXPRESSION "static9000 seed 3: 9390 samples, 46.000 s")
mpcal_add_program_test(emu_tool_bad_scenario
  COMMAND adis-emu --check ${CMAKE_CURRENT_SOURCE_DIR}/data/bad_keyword.scn
  LABELS emulator)
set_tests_properties(emu_tool_bad_scenario PROPERTIES
  PASS_REGULAR_EXPRESSION "bad_keyword.scn:3: unknown keyword 'rset'")

# The truth file of a run is valid JSON (checked with the build machine's Python).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
set_tests_properties(emu_tool_run_static9000 PROPERTIES FIXTURES_SETUP emu_truth)
add_test(NAME emu_tool_truth_is_json
  COMMAND ${Python3_EXECUTABLE} -c
    "import json,sys; d=json.load(open(sys.argv[1])); assert d['format']=='mpcal-emulator-truth' and d['seed']==3 and len(d['poses'])==1, d.keys()"
    ${CMAKE_CURRENT_BINARY_DIR}/static9000.truth.json)
set_tests_properties(emu_tool_truth_is_json PROPERTIES FIXTURES_REQUIRED emu_truth LABELS emulator)
