# Tests of mpcal_core and the mpcal command line.
if(NOT TARGET mpcal_core)
  return()
endif()

add_executable(mpcal_make_session make_session.cpp)
target_link_libraries(mpcal_make_session PRIVATE mpcal_core)
