# adisd, the board firmware (C11). Owned by the firmware issue; the fixed-point
# Kalman filter lives in kalman/.
foreach(part kalman)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
