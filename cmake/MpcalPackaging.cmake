# The board package: `cpack` in a firmware build makes adisd_<version>_<arch>.deb
# holding the daemon, its systemd unit and its default configuration (a conffile).
# The Architecture field comes from the toolchain (MPCAL_DEB_ARCH) or, natively,
# from dpkg; CPack alone would always say the build machine's architecture.
if(NOT MPCAL_BUILD_FIRMWARE)
  return()
endif()

if(NOT MPCAL_DEB_ARCH)
  execute_process(COMMAND dpkg --print-architecture OUTPUT_VARIABLE MPCAL_DEB_ARCH
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
if(NOT MPCAL_DEB_ARCH)
  set(MPCAL_DEB_ARCH amd64)
endif()

set(MPCAL_CONFFILES /etc/adisd/adisd.conf)
set(_deb_dir ${CMAKE_BINARY_DIR}/deb-control)
file(MAKE_DIRECTORY ${_deb_dir})
string(REPLACE ";" "\n" _conffiles "${MPCAL_CONFFILES}")
file(WRITE ${_deb_dir}/conffiles "${_conffiles}\n")
foreach(script postinst prerm postrm)
  configure_file(${CMAKE_CURRENT_LIST_DIR}/deb/${script}.in ${_deb_dir}/${script} @ONLY
                 FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE
                                  WORLD_READ WORLD_EXECUTE)
endforeach()

# Runtime libraries of adisd, by the libgpiod API it was built against.
set(_deps "libc6 (>= 2.36)" "libinih1 (>= 53)")
if(MPCAL_GPIOD_API EQUAL 2)
  list(APPEND _deps "libgpiod3 (>= 2.0)")
elseif(MPCAL_GPIOD_API EQUAL 1)
  list(APPEND _deps "libgpiod2 (>= 1.6)")
endif()
list(APPEND _deps ${MPCAL_FIRMWARE_EXTRA_DEPENDS})
string(REPLACE ";" ", " _deps "${_deps}")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME adisd)
set(CPACK_PACKAGE_VENDOR "mpcal")
set(CPACK_PACKAGE_CONTACT "mpcal maintainers <mpcal@users.noreply.github.com>")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "ADIS16350 IMU daemon: 200 Hz acquisition, calibration, fixed-point Kalman filter, SocketCAN")
set(CPACK_PACKAGE_DESCRIPTION "adisd drives an Analog Devices ADIS16350 over spidev, paced by its data-ready line through libgpiod, applies an mpcal calibration and a fixed-point Kalman filter, and streams over SocketCAN and to files.")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL firmware)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_NAME adisd)
set(CPACK_DEBIAN_FIRMWARE_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${MPCAL_DEB_ARCH})
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_ARCHITECTURE ${MPCAL_DEB_ARCH})
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_DEPENDS "${_deps}")
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_CONTROL_EXTRA
    ${_deb_dir}/conffiles ${_deb_dir}/postinst ${_deb_dir}/prerm ${_deb_dir}/postrm)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_CONTROL_STRICT_PERMISSION ON)
set(CPACK_OUTPUT_FILE_PREFIX ${CMAKE_BINARY_DIR}/packages)
include(CPack)
