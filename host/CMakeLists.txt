# mpcal, the host calibrator (C++17, Eigen).
foreach(part kalman)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
