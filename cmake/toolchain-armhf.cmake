# Cross build for armhf (armhf): dpkg --add-architecture armhf; apt-get install
# g++-arm-linux-gnueabihf pkgconf:armhf libgpiod-dev:armhf libinih-dev:armhf libgtest-dev:armhf
# (cmake/mpcal.sh cross armhf does this).
set(CMAKE_SYSTEM_PROCESSOR arm)
set(MPCAL_TARGET_TRIPLET arm-linux-gnueabihf)
set(MPCAL_DEB_ARCH armhf)
set(MPCAL_QEMU qemu-arm)
include(${CMAKE_CURRENT_LIST_DIR}/toolchain-debian-cross.cmake)
