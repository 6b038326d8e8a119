# mpcal, the host calibrator (C++17, Eigen).
foreach(part kalman)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

# All logic lives in mpcal_core so the tests exercise exactly what the tool runs.
add_library(mpcal_core STATIC
  core/units.cpp
  core/text_input.cpp
  core/detect.cpp
  core/model.cpp
  core/fit.cpp
  core/calibrate.cpp
  core/calib_file.cpp
  core/input.cpp
  core/report.cpp
  core/apply.cpp
)
# Recordings and candump logs come through the formats library when it is built.
if(TARGET mpcal_formats)
  target_sources(mpcal_core PRIVATE core/input_formats.cpp)
  target_link_libraries(mpcal_core PUBLIC mpcal_formats)
else()
  target_sources(mpcal_core PRIVATE core/input_noformats.cpp)
endif()
target_include_directories(mpcal_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mpcal_core PUBLIC mpcal_common_headers Eigen3::Eigen nlohmann_json::nlohmann_json)
# Eigen without optimisation is some 50x slower: the Monte Carlo tests would not fit
# the CI budget in the Debug (ASan) build. -O1 keeps debugging usable.
set(MPCAL_HOST_DEBUG_OPT "$<$<CONFIG:Debug>:-O1>" CACHE INTERNAL "")
target_compile_options(mpcal_core PRIVATE ${MPCAL_HOST_DEBUG_OPT})

add_executable(mpcal app/main.cpp app/commands.cpp app/optional_stubs.cpp)
target_link_libraries(mpcal PRIVATE mpcal_core CLI11::CLI11)
target_compile_options(mpcal PRIVATE ${MPCAL_HOST_DEBUG_OPT})
# mpcal capture: SocketCAN + the CAN reassembler of the formats library.
if(TARGET mpcal_formats)
  target_sources(mpcal PRIVATE app/capture.cpp)
  target_compile_definitions(mpcal PRIVATE MPCAL_HAVE_CAPTURE)
endif()
# mpcal kf: the Kalman engineer's double reference (host/kalman).
if(TARGET mpcal_kf_reference)
  target_sources(mpcal PRIVATE app/kf_cmd.cpp)
  target_link_libraries(mpcal PRIVATE mpcal_kf_reference)
  target_compile_definitions(mpcal PRIVATE MPCAL_HAVE_KF)
endif()
install(TARGETS mpcal RUNTIME DESTINATION bin COMPONENT host)
