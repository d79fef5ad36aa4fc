# The Debian packages, by CPack (`cpack -G DEB` in the build directory): palm (what a host runs:
# component runtime) and palm-dev (the level libraries and their CMake package: component dev).
# Installed under /usr, settings under /etc/palm (conffiles); the runtime dependencies come from
# dpkg-shlibdeps on the installed executables; postinst makes the system user palm.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME palm)
set(CPACK_PACKAGE_VENDOR "palm")
set(CPACK_PACKAGE_CONTACT "palm maintainers <palm@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "DDS nodes that manipulate an object with a changing number of fingers")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_INSTALL_PREFIX /usr)  # the prefix of the staged install (CPACK_SET_DESTDIR)
# /etc/palm is outside the prefix: CPack stages through DESTDIR so that it lands in the package.
set(CPACK_SET_DESTDIR ON)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_COMPONENTS_ALL runtime dev)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_NAME palm)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_DEPENDS "adduser, python3, python3-yaml")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_RECOMMENDS "fastdds-tools, chrony | linuxptp")
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_EXTRA
    ${PROJECT_SOURCE_DIR}/deploy/debian/conffiles ${PROJECT_SOURCE_DIR}/deploy/debian/postinst
    ${PROJECT_SOURCE_DIR}/deploy/debian/postrm)
set(CPACK_DEBIAN_RUNTIME_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_DEBIAN_DEV_PACKAGE_NAME palm-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS "libeigen3-dev (>= 3.4), libnlopt-dev")
set(CPACK_DEBIAN_DEV_PACKAGE_SHLIBDEPS OFF)
include(CPack)
