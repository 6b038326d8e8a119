# Cross build for aarch64 (arm64) with Debian's cross compiler and multiarch -dev
# packages (dpkg --add-architecture arm64; apt-get install crossbuild-essential-arm64
# libgpiod-dev:arm64 libinih-dev:arm64 libgtest-dev:arm64). Tests run under
# qemu-user through CMAKE_CROSSCOMPILING_EMULATOR: binfmt is not registered on the
# build machines, so the emulator has to be named.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(MPCAL_TARGET_TRIPLET aarch64-linux-gnu)
set(MPCAL_DEB_ARCH arm64 CACHE STRING "Debian architecture of the packages")

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# Debian's multiarch libraries live in /usr/lib/aarch64-linux-gnu, outside the cross sysroot.
list(APPEND CMAKE_FIND_ROOT_PATH /usr)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(PKG_CONFIG_EXECUTABLE /usr/bin/aarch64-linux-gnu-pkg-config CACHE FILEPATH "pkg-config for arm64")
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64;-L;/usr/aarch64-linux-gnu)
