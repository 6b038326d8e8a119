# Shared by the cross toolchain files: Debian's cross compiler and multiarch -dev
# packages for MPCAL_TARGET_TRIPLET. Tests run under qemu-user through
# CMAKE_CROSSCOMPILING_EMULATOR: binfmt is not registered on the build machines,
# so the emulator has to be named.
set(CMAKE_SYSTEM_NAME Linux)
set(MPCAL_DEB_ARCH ${MPCAL_DEB_ARCH} CACHE STRING "Debian architecture of the packages")

set(CMAKE_C_COMPILER ${MPCAL_TARGET_TRIPLET}-gcc)
set(CMAKE_CXX_COMPILER ${MPCAL_TARGET_TRIPLET}-g++)
set(CMAKE_FIND_ROOT_PATH /usr/${MPCAL_TARGET_TRIPLET})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# Debian's multiarch libraries live in /usr/lib/<triplet>, outside the cross sysroot.
list(APPEND CMAKE_FIND_ROOT_PATH /usr)
set(CMAKE_LIBRARY_ARCHITECTURE ${MPCAL_TARGET_TRIPLET})

set(PKG_CONFIG_EXECUTABLE /usr/bin/${MPCAL_TARGET_TRIPLET}-pkg-config
    CACHE FILEPATH "pkg-config for ${MPCAL_DEB_ARCH}")
set(CMAKE_CROSSCOMPILING_EMULATOR ${MPCAL_QEMU};-L;/usr/${MPCAL_TARGET_TRIPLET})
