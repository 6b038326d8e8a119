# Double-precision reference of the static-case Kalman filter (full 9-state
# Eigen form) and the writer of the paper's Figure 1-5 series.
add_library(mpcal_kf_reference STATIC kf_reference.cpp kf_series.cpp)
target_include_directories(mpcal_kf_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                                                     ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(mpcal_kf_reference PUBLIC Eigen3::Eigen mpcal_common_headers)
