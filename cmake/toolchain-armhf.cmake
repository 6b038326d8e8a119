# Cross build for armhf (armhf) with Debian's cross compiler and multiarch -dev
# packages (dpkg --add-architecture armhf; apt-get install crossbuild-essential-armhf
# libgpiod-dev:armhf libinih-dev:armhf libgtest-dev:armhf). Tests run under
# qemu-user through CMAKE_CROSSCOMPILING_EMULATOR: binfmt is not registered on the
# build machines, so the emulator has to be named.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(MPCAL_TARGET_TRIPLET arm-linux-gnueabihf)
set(MPCAL_DEB_ARCH armhf CACHE STRING "Debian architecture of the packages")

set(CMAKE_C_COMPILER arm-linux-gnueabihf-gcc)
set(CMAKE_CXX_COMPILER arm-linux-gnueabihf-g++)
set(CMAKE_FIND_ROOT_PATH /usr/arm-linux-gnueabihf)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
# Debian's multiarch libraries live in /usr/lib/arm-linux-gnueabihf, outside the cross sysroot.
list(APPEND CMAKE_FIND_ROOT_PATH /usr)
set(CMAKE_LIBRARY_ARCHITECTURE arm-linux-gnueabihf)

set(PKG_CONFIG_EXECUTABLE /usr/bin/arm-linux-gnueabihf-pkg-config CACHE FILEPATH "pkg-config for armhf")
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-arm;-L;/usr/arm-linux-gnueabihf)
