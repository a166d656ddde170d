# CPack: `cpack -G DEB` in a build tree makes respgate_<version>_<arch>.deb holding everything
# `cmake --install` puts, installed under /usr with the site templates in /etc/respgate
# (conffiles: dpkg keeps a site's edits on upgrade). docs/packaging.md says what the maintainer
# scripts in packaging/deb/ do and do not do.
# CPack packages what was built: it does not build `all` first (which holds the tests, minutes on
# a small machine). Build the tools and the manual pages (the default target) before cpack. The
# same holds for `make install`; `cmake --install` never builds anyway.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME respgate)
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_CONTACT "respgate maintainers <respgate@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "respiratory gating daemon for radiotherapy (ToF camera to beam permit)")
# Installed as the package will be: prefix /usr, with DESTDIR into CPack's staging tree, so
# that the absolute /etc/respgate (config/CMakeLists.txt) lands inside the package too.
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# The programs without their debug information (a build type with -g keeps it in the build tree).
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# The libraries the programs link come from dpkg-shlibdeps (dpkg-dev); added to them: what the
# maintainer scripts run (systemd-sysusers, systemd-tmpfiles) and respgate-site-pki (openssl).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd, openssl")
# respgate::wire's users build with Cyclone's headers and idlc.
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "cyclonedds-dev, cyclonedds-tools")
set(_rg_deb "${CMAKE_CURRENT_LIST_DIR}/../packaging/deb")
# The site templates' directory in the package: a relative sysconfdir under the prefix /usr is
# /etc (as GNUInstallDirs has it, and as config/CMakeLists.txt installs it).
if(IS_ABSOLUTE "${CMAKE_INSTALL_SYSCONFDIR}")
  set(RESPGATE_DEB_CONFIG_DIR "${CMAKE_INSTALL_SYSCONFDIR}/respgate")
else()
  set(RESPGATE_DEB_CONFIG_DIR "/${CMAKE_INSTALL_SYSCONFDIR}/respgate")
endif()
configure_file("${_rg_deb}/conffiles.in" "${CMAKE_BINARY_DIR}/packaging/deb/conffiles" @ONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
  "${CMAKE_BINARY_DIR}/packaging/deb/conffiles" "${_rg_deb}/postinst" "${_rg_deb}/prerm" "${_rg_deb}/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
