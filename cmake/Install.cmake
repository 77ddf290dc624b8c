# What `cmake --install` puts on the crane's PC, and the Debian package CPack builds from it
# (`cpack -G DEB` in the build directory). Only the production programs are installed: antiswayd
# and antiswayctl; the simulator, crane-scenario and the test tools stay in the build tree.
#
# The paths that depend on the prefix are decided when installing, not when configuring, so that
# `cmake --install build --prefix /usr` and the package (prefix /usr) get /etc and /usr/bin in
# the unit, and another prefix gets its own: the configuration goes to /etc/antisway for the
# prefix /usr (the FHS), else to PREFIX/etc/antisway.
include(GNUInstallDirs)

if(TARGET antiswayd)
  install(TARGETS antiswayd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
if(TARGET antiswayctl)
  install(TARGETS antiswayctl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
# The service user, created by systemd-sysusers (the package's postinst runs it).
install(FILES ${PROJECT_SOURCE_DIR}/systemd/antisway.sysusers.conf
        DESTINATION lib/sysusers.d RENAME antisway.conf)

set(ANTISWAY_UNIT_SOURCE ${PROJECT_SOURCE_DIR}/systemd/antiswayd.service)
set(ANTISWAY_CONFIG_SOURCE ${PROJECT_SOURCE_DIR}/config/antiswayd.yaml)
set(ANTISWAY_INSTALL_STAGING ${PROJECT_BINARY_DIR}/install)
install(CODE "
  set(prefix \"\${CMAKE_INSTALL_PREFIX}\")
  if(prefix STREQUAL \"/usr\")
    set(etc /etc)
  else()
    set(etc \"\${prefix}/etc\")
  endif()
  # systemd/antiswayd.service names /usr/bin/antiswayd, /etc/antisway and /usr/share/doc/antisway.
  file(READ \"${ANTISWAY_UNIT_SOURCE}\" unit)
  string(REPLACE \"/usr/bin/antiswayd\" \"\${prefix}/${CMAKE_INSTALL_BINDIR}/antiswayd\" unit \"\${unit}\")
  string(REPLACE \"/etc/antisway\" \"\${etc}/antisway\" unit \"\${unit}\")
  string(REPLACE \"/usr/share/doc/antisway/\" \"\${prefix}/${CMAKE_INSTALL_DOCDIR}/\" unit \"\${unit}\")
  file(WRITE \"${ANTISWAY_INSTALL_STAGING}/antiswayd.service\" \"\${unit}\")
  file(INSTALL DESTINATION \"\${prefix}/lib/systemd/system\" TYPE FILE
       FILES \"${ANTISWAY_INSTALL_STAGING}/antiswayd.service\")
  # The commented template as the configuration (a conffile of the package: dpkg keeps edits).
  file(INSTALL DESTINATION \"\${etc}/antisway\" TYPE FILE FILES \"${ANTISWAY_CONFIG_SOURCE}\")
")

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME antisway)
set(CPACK_PACKAGE_VENDOR "antisway")
set(CPACK_PACKAGE_CONTACT "antisway maintainers <antisway@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "anti-sway crane controller daemon (MPC-PID over CANopen)")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION misc)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # the run-time libraries from the binaries (dpkg-shlibdeps)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "can-utils")
configure_file(${PROJECT_SOURCE_DIR}/cmake/deb/postinst ${PROJECT_BINARY_DIR}/deb/postinst COPYONLY)
configure_file(${PROJECT_SOURCE_DIR}/cmake/deb/conffiles ${PROJECT_BINARY_DIR}/deb/conffiles COPYONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${PROJECT_BINARY_DIR}/deb/postinst
    ${PROJECT_BINARY_DIR}/deb/conffiles)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
include(CPack)
