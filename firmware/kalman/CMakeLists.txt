# The fixed-point Kalman filter of the paper's static case (eq. 13-15) for
# adisd, and its float32 twin for comparison. C11, integer only in kf_fixed.c
# apart from the start-up conversion kf_params_from_design().
add_library(mpcal_kf_fixed STATIC kf_fixed.c)
target_include_directories(mpcal_kf_fixed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mpcal_kf_fixed PUBLIC mpcal_common_headers)

add_library(mpcal_kf_float STATIC kf_float.c)
target_include_directories(mpcal_kf_float PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# kf_design and kf_design_default() come from the fixed-point library
target_link_libraries(mpcal_kf_float PUBLIC mpcal_kf_fixed)
