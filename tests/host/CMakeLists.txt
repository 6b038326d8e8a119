# Tests of mpcal_core and the mpcal command line (not built when the host tool is not:
# MPCAL_BUILD_HOST is off in cross builds).
if(NOT MPCAL_BUILD_HOST)
  return()
endif()

add_executable(mpcal_make_session make_session.cpp)
target_link_libraries(mpcal_make_session PRIVATE mpcal_core)

mpcal_add_gtest(mpcal_host_model SOURCES test_model.cpp LIBS mpcal_core LABELS host)
target_compile_options(mpcal_host_model PRIVATE ${MPCAL_HOST_DEBUG_OPT})

mpcal_add_gtest(mpcal_host_montecarlo SOURCES test_montecarlo.cpp LIBS mpcal_core LABELS host)
target_compile_options(mpcal_host_montecarlo PRIVATE ${MPCAL_HOST_DEBUG_OPT})

mpcal_add_gtest(mpcal_host_input SOURCES test_input.cpp LIBS mpcal_core LABELS host)
mpcal_add_gtest(mpcal_host_collector SOURCES test_collector.cpp LIBS mpcal_core LABELS host)

mpcal_add_gtest(mpcal_host_emulator SOURCES test_emulator.cpp LIBS mpcal_core mpcal_emu LABELS host long)
target_compile_options(mpcal_host_emulator PRIVATE ${MPCAL_HOST_DEBUG_OPT})

mpcal_add_gtest(mpcal_host_cli SOURCES test_cli.cpp LIBS mpcal_core LABELS host)
target_compile_definitions(mpcal_host_cli PRIVATE MPCAL_EXE="$<TARGET_FILE:mpcal>")
target_compile_options(mpcal_host_cli PRIVATE ${MPCAL_HOST_DEBUG_OPT})
add_dependencies(mpcal_host_cli mpcal)

# Benchmark, not a test (see host/README.md, Performance).
add_executable(mpcal_bench_fit bench_fit.cpp)
target_link_libraries(mpcal_bench_fit PRIVATE mpcal_core)

if(TARGET mpcal AND TARGET adisd)
  mpcal_add_gtest(mpcal_host_chain SOURCES test_chain.cpp LABELS host long)
  target_compile_definitions(mpcal_host_chain PRIVATE MPCAL_EXE="$<TARGET_FILE:mpcal>"
                                                      ADISD_EXE="$<TARGET_FILE:adisd>")
  add_dependencies(mpcal_host_chain mpcal adisd)
endif()
