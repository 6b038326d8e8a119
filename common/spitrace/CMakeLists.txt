# SPI traces: recorder (wraps any struct mpcal_spi_bus), reader, replay bus.
add_library(mpcal_spitrace STATIC spitrace.c)
target_link_libraries(mpcal_spitrace PUBLIC mpcal_common_headers)
set_target_properties(mpcal_spitrace PROPERTIES POSITION_INDEPENDENT_CODE ON)
