# Tests of the shared wire and file formats (common/formats). Pure logic: no
# CAN socket needed. The cross-checks against can-utils' log2asc and
# python3-can run only natively and skip when the tools are missing.
if(CMAKE_CROSSCOMPILING)
  set(_fmt_host_tools 0)
else()
  set(_fmt_host_tools 1)
endif()
mpcal_add_gtest(test_formats
  SOURCES test_can_pack.cpp test_can_decoder.cpp test_dbc.cpp test_candump.cpp test_recording.cpp
          test_robustness.cpp
  LIBS mpcal_formats
  LABELS formats)
target_compile_definitions(test_formats PRIVATE MPCAL_FORMATS_HOST_TOOLS=${_fmt_host_tools})
