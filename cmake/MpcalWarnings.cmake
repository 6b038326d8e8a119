# Warnings are errors everywhere. C code (firmware, emulator, formats) also gets
# -Wconversion and -Wsign-conversion: fixed-point code must never narrow silently.
# Host C++ gets -Wall -Wextra -Werror only: Eigen's headers are not -Wconversion clean.
set(MPCAL_C_WARNINGS -Wall -Wextra -Werror -Wconversion -Wsign-conversion -Wshadow
    -Wstrict-prototypes -Wmissing-prototypes -Wpointer-arith -Wundef -Wvla)
set(MPCAL_CXX_WARNINGS -Wall -Wextra -Werror -Wshadow -Wnon-virtual-dtor)

add_compile_options(
  "$<$<COMPILE_LANGUAGE:C>:${MPCAL_C_WARNINGS}>"
  "$<$<COMPILE_LANGUAGE:CXX>:${MPCAL_CXX_WARNINGS}>")
add_compile_definitions(_GNU_SOURCE)

if(MPCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()
if(MPCAL_FUZZ)
  # Coverage instrumentation for every library the fuzz targets link.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
