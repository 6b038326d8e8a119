# adisd, the board firmware (C11); the fixed-point Kalman filter lives in
# kalman/.
add_subdirectory(kalman)

# adisd_core: all the daemon logic, as a static library so the tests link the
# same code the executable runs.
set(ADISD_CORE_SOURCES
  src/clock.c
  src/spidev.c
  src/drdy_timer.c
  src/adis.c
  src/resampler.c
  src/json.c
  src/calib.c
  src/log.c
  src/config.c
  src/config_keys.c
  src/config_file.c
  src/stats.c
  src/virtual_sensor.c
  src/setup.c
  src/pipeline.c
  src/run.c
  src/outputs.c
  src/stats_report.c
  src/socketcan.c
  src/candump_file.c
  src/output_file.c
)
if(MPCAL_GPIOD_API EQUAL 2)
  list(APPEND ADISD_CORE_SOURCES src/gpiod_v2.c)
elseif(MPCAL_GPIOD_API EQUAL 1)
  list(APPEND ADISD_CORE_SOURCES src/gpiod_v1.c)
else()
  list(APPEND ADISD_CORE_SOURCES src/gpiod_none.c)
endif()

add_library(adisd_core STATIC ${ADISD_CORE_SOURCES})
target_include_directories(adisd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The wire and file formats, the emulator, SPI traces (common/) and the Kalman
# filter (kalman/).
target_link_libraries(adisd_core PUBLIC mpcal_common_headers mpcal_formats mpcal_emu
                                        mpcal_spitrace mpcal_kf_fixed PkgConfig::INIH)
# A library name that is not a target is an error when the build is generated,
# not a silently missing part.
set_target_properties(adisd_core PROPERTIES LINK_LIBRARIES_ONLY_TARGETS ON)
if(MPCAL_GPIOD_API GREATER 0)
  target_link_libraries(adisd_core PUBLIC PkgConfig::GPIOD)
endif()
target_compile_definitions(adisd_core PUBLIC ADISD_VERSION="${PROJECT_VERSION}"
                                             MPCAL_GPIOD_API=${MPCAL_GPIOD_API})
target_compile_definitions(adisd_core PRIVATE
  ADISD_SCENARIO_DIR_SRC="${PROJECT_SOURCE_DIR}/common/scenarios"
  ADISD_SCENARIO_DIR_INSTALL="${CMAKE_INSTALL_FULL_DATADIR}/mpcal/scenarios")

add_executable(adisd src/main.c)
target_link_libraries(adisd PRIVATE adisd_core)

install(TARGETS adisd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR} COMPONENT firmware)
install(FILES packaging/adisd.service DESTINATION lib/systemd/system COMPONENT firmware)
install(FILES packaging/adisd.conf DESTINATION /etc/adisd COMPONENT firmware)

# The benchmarks of the sample path and the resampler: tests/bench/firmware/.
