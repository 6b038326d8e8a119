# Shared wire and file formats: the sample struct's CAN layout (packer and
# reassembler), can-utils candump log lines, and adisd's native recording.
# Pure C11, no OS headers beyond stdio, so it builds for the board and the host.
add_library(mpcal_formats STATIC
  can_layout.c
  can_decoder.c
  candump.c
  crc32.c
  recording.c)
target_link_libraries(mpcal_formats PUBLIC mpcal_common_headers)
target_include_directories(mpcal_formats PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set_target_properties(mpcal_formats PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON
                                               POSITION_INDEPENDENT_CODE ON)

# Bus-load calculator (README.md, "Bus load"): runs the packer over one
# second of samples and sums the frame lengths.
add_executable(mpcal-can-busload busload.c)
target_link_libraries(mpcal-can-busload PRIVATE mpcal_formats)
