# The ADIS16350 emulator (C11): used by adisd (--sensor emu:), the tests and the
# host's Monte Carlo. No allocation after adis_emu_create.
add_library(mpcal_emu STATIC
  emu.c
  sampling.c
  rng.c
  fixture.c
  scenario.c
  unit_model.c
  spibus.c
  truth.c)
target_link_libraries(mpcal_emu PUBLIC mpcal_common_headers)
target_include_directories(mpcal_emu PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(mpcal_emu PROPERTIES POSITION_INDEPENDENT_CODE ON)

# adis-emu: run a scenario at the physics level, write samples and ground truth.
add_executable(adis-emu adis_emu_main.c)
target_link_libraries(adis-emu PRIVATE mpcal_emu)
install(TARGETS adis-emu RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT firmware)
