# Shared wire and file formats: the sample struct's CAN layout (signal table,
# packer, reassembler, bus load, DBC), can-utils candump log lines, and adisd's
# native recording. Pure C11, no OS headers beyond stdio, so it builds for the
# board and the host.
add_library(mpcal_formats STATIC
  busload.c
  can_dbc.c
  can_decoder.c
  can_decoder_time.c
  can_layout.c
  can_signals.c
  candump.c
  crc32.c
  recording.c)
target_link_libraries(mpcal_formats PUBLIC mpcal_common_headers)
target_include_directories(mpcal_formats PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(mpcal_formats PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON
                                               POSITION_INDEPENDENT_CODE ON)

# Bus-load calculator (README.md, "Bus load"): runs the packer over one
# second of samples and sums the frame lengths.
add_executable(mpcal-can-busload busload_cli.c)
target_link_libraries(mpcal-can-busload PRIVATE mpcal_formats)

# The DBC of the layout, written from the signal table at build time
# (build/.../common/formats/adisd.dbc). The committed adisd.dbc beside this
# file is for users without a build; a test checks it is this output byte for
# byte. Cross builds run the generator through the target emulator.
add_executable(mpcal-can-dbc can_dbc_main.c)
target_link_libraries(mpcal-can-dbc PRIVATE mpcal_formats)
set(MPCAL_GENERATED_DBC ${CMAKE_CURRENT_BINARY_DIR}/adisd.dbc CACHE INTERNAL
    "adisd.dbc written from the signal table")
add_custom_command(OUTPUT ${MPCAL_GENERATED_DBC}
  COMMAND mpcal-can-dbc ${MPCAL_GENERATED_DBC}
  DEPENDS mpcal-can-dbc
  COMMENT "Writing adisd.dbc from the CAN signal table")
add_custom_target(mpcal_can_dbc ALL DEPENDS ${MPCAL_GENERATED_DBC})
