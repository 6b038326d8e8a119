# Cross build for aarch64 (arm64): dpkg --add-architecture arm64; apt-get install
# g++-aarch64-linux-gnu pkgconf:arm64 libgpiod-dev:arm64 libinih-dev:arm64 libgtest-dev:arm64
# (cmake/mpcal.sh cross aarch64 does this).
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(MPCAL_TARGET_TRIPLET aarch64-linux-gnu)
set(MPCAL_DEB_ARCH arm64)
set(MPCAL_QEMU qemu-aarch64)
include(${CMAKE_CURRENT_LIST_DIR}/toolchain-debian-cross.cmake)
