# What both halves share: datasheet constants, physics, wire and file formats,
# the ADIS16350 emulator, SPI traces, fixed-point helpers.
add_library(mpcal_common_headers INTERFACE)
target_include_directories(mpcal_common_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_library(MPCAL_LIBM m)
if(MPCAL_LIBM)
  target_link_libraries(mpcal_common_headers INTERFACE ${MPCAL_LIBM})
endif()

add_subdirectory(formats)
add_subdirectory(emulator)
add_subdirectory(spitrace)

# The board package carries the scenarios, so a user can rehearse a session with
# `adisd --sensor emu:paper39` before the sensor is wired.
install(DIRECTORY scenarios/ DESTINATION ${CMAKE_INSTALL_DATADIR}/mpcal/scenarios
        COMPONENT firmware FILES_MATCHING PATTERN "*.scn")
