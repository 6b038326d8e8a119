# mpcal, the host calibrator (C++17, Eigen).
add_subdirectory(kalman)

# All logic lives in mpcal_core so the tests exercise exactly what the tool runs.
add_library(mpcal_core STATIC
  core/units.cpp
  core/series.cpp
  core/text_input.cpp
  core/block_pool.cpp
  core/detect.cpp
  core/model.cpp
  core/fit.cpp
  core/wander.cpp
  core/temperature.cpp
  core/temperature_fold.cpp
  core/noise_source.cpp
  core/calibrate.cpp
  core/gyro_motion.cpp
  core/calibration.cpp
  core/calibration_json.cpp
  core/check.cpp
  core/input.cpp
  core/sample_pipe.cpp
  core/parallel.cpp
  core/mapped_file.cpp
  core/user_file.cpp
  core/report.cpp
  core/allan.cpp
  core/noise_fit.cpp
  core/drift_budget.cpp
  core/html_report.cpp
  core/capture_guide.cpp
)
# The report inlines Chart.js from Debian's libjs-chart.js at run time (the mpcal
# package depends on it); MPCAL_CHARTJS in the environment overrides the path.
set(MPCAL_CHARTJS_PATH "/usr/share/javascript/chart.js/chart.min.js" CACHE FILEPATH
    "Chart.js that mpcal report inlines (Debian: libjs-chart.js)")
set_property(SOURCE core/html_report.cpp APPEND PROPERTY COMPILE_DEFINITIONS
             MPCAL_CHARTJS_PATH="${MPCAL_CHARTJS_PATH}")
# Recordings and candump logs come through the formats library (common/formats).
target_sources(mpcal_core PRIVATE core/input_formats.cpp core/sample_collector.cpp)
target_link_libraries(mpcal_core PUBLIC mpcal_formats Threads::Threads)
target_include_directories(mpcal_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mpcal_core PUBLIC mpcal_common_headers Eigen3::Eigen nlohmann_json::nlohmann_json)
target_link_libraries(mpcal_core PRIVATE FastFloat::fast_float)
# Eigen without optimisation is some 50x slower: the Monte Carlo tests would not fit
# the CI budget in the Debug (ASan) build. -O1 keeps debugging usable.
set(MPCAL_HOST_DEBUG_OPT "$<$<CONFIG:Debug>:-O1>" CACHE INTERNAL "")
target_compile_options(mpcal_core PRIVATE ${MPCAL_HOST_DEBUG_OPT})

add_executable(mpcal
  app/main.cpp
  app/commands.cpp
  app/fit_cmd.cpp
  app/detect_cmd.cpp
  app/apply_cmd.cpp
  app/capture.cpp
  app/capture_view.cpp
  app/kf_cmd.cpp
  app/noise_cmd.cpp
)
target_link_libraries(mpcal PRIVATE mpcal_core CLI11::CLI11)
target_compile_options(mpcal PRIVATE ${MPCAL_HOST_DEBUG_OPT})
# mpcal capture uses SocketCAN and the formats library; mpcal kf the double reference filter.
target_link_libraries(mpcal PRIVATE mpcal_kf_reference)
# Resolving libstdc++'s symbols at every start costs about 0.5 ms of a 15 ms fit (the
# loader's share, host/README.md Performance); linked in, the run-time linker has only
# libc and libm left. Not with the sanitizers, whose runtimes want the shared library.
if(NOT MPCAL_SANITIZE AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_link_options(mpcal PRIVATE -static-libstdc++ -static-libgcc)
endif()
install(TARGETS mpcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT host)
