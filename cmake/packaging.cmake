# Installation and the Debian package: the man pages (scdoc), the systemd unit generated for the
# installed paths, the configuration file, and CPack's DEB generator.
#   cmake --install build                  (prefix from CMAKE_INSTALL_PREFIX, /usr/local)
#   cd build && cpack -G DEB               -> nightsky_<version>_<arch>.deb, prefix /usr

option(NIGHTSKY_MANPAGES "Build the man pages (needs scdoc)" ON)

# The systemd directories are relative to the prefix, so that `cmake --install --prefix` and the
# package move them with everything else (/usr/local/lib/systemd/system is on systemd's unit
# path, as /usr/lib/systemd/system is).
set(NIGHTSKY_SYSTEMDUNITDIR "lib/systemd/system" CACHE STRING "systemd unit directory (relative to the prefix)")
set(NIGHTSKY_SYSUSERSDIR "lib/sysusers.d" CACHE STRING "sysusers.d directory (relative to the prefix)")
mark_as_advanced(NIGHTSKY_SYSTEMDUNITDIR NIGHTSKY_SYSUSERSDIR)
# Installed to /usr (the package), the unit goes where the distribution's systemd wants it:
# Debian 12's pkg-config says /lib/systemd/system (dh_installsystemd's directory too).
pkg_get_variable(nightsky_pc_unitdir systemd systemdsystemunitdir)
if(NOT nightsky_pc_unitdir)
  set(nightsky_pc_unitdir /lib/systemd/system)
endif()
set(NIGHTSKY_SYSTEMD_USR_UNITDIR "${nightsky_pc_unitdir}"
    CACHE STRING "systemd unit directory when installing to the prefix /usr")
mark_as_advanced(NIGHTSKY_SYSTEMD_USR_UNITDIR)

# ---- Man pages: docs/man/<page>.<section>.scd -> build/man/<page>.<section>.gz
if(NIGHTSKY_MANPAGES)
  find_program(NIGHTSKY_SCDOC scdoc)
  find_program(NIGHTSKY_GZIP gzip)
  if(NOT NIGHTSKY_SCDOC OR NOT NIGHTSKY_GZIP)
    message(FATAL_ERROR "the man pages need scdoc and gzip (tools/install-deps.sh installs "
                        "them), or configure with -DNIGHTSKY_MANPAGES=OFF")
  endif()
  file(GLOB nightsky_man_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/docs/man/*.scd)
  set(nightsky_man_pages)
  foreach(src IN LISTS nightsky_man_sources)
    get_filename_component(page "${src}" NAME_WLE)  # nightskyd.8
    string(REGEX MATCH "[0-9]$" section "${page}")
    set(out ${PROJECT_BINARY_DIR}/man/${page})
    # gzip -n: no name or time stamp inside, so that the package is reproducible.
    add_custom_command(
      OUTPUT ${out} ${out}.gz
      COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/man
      COMMAND ${NIGHTSKY_SCDOC} < ${src} > ${out}
      COMMAND ${NIGHTSKY_GZIP} -9nc ${out} > ${out}.gz
      DEPENDS ${src}
      COMMENT "Man page ${page}"
      VERBATIM)
    list(APPEND nightsky_man_pages ${out}.gz)
    install(FILES ${out}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man${section})
  endforeach()
  add_custom_target(nightsky_man ALL DEPENDS ${nightsky_man_pages})
endif()

# ---- The systemd unit, the system user, the configuration file
include(${CMAKE_CURRENT_LIST_DIR}/nightsky_unit.cmake)
# The unit for the configured prefix, in the build tree (what `cmake --install` writes with it).
nightsky_configure_unit(${PROJECT_SOURCE_DIR}/systemd/nightsky@.service.in
                        ${PROJECT_BINARY_DIR}/systemd/nightsky@.service
                        "${CMAKE_INSTALL_PREFIX}" "${CMAKE_INSTALL_SBINDIR}"
                        "${CMAKE_INSTALL_DOCDIR}" "${CMAKE_INSTALL_SYSCONFDIR}")
# The installed one is written at install time, for the prefix installed to.
install(CODE "
  set(NIGHTSKY_UNIT_INSTALLING ON)
  set(NIGHTSKY_UNIT_TEMPLATE \"${PROJECT_SOURCE_DIR}/systemd/nightsky@.service.in\")
  set(NIGHTSKY_CONFIG_SOURCE \"${PROJECT_SOURCE_DIR}/config/nightsky.toml\")
  set(NIGHTSKY_SYSTEMDUNITDIR \"${NIGHTSKY_SYSTEMDUNITDIR}\")
  set(NIGHTSKY_SBINDIR \"${CMAKE_INSTALL_SBINDIR}\")
  set(NIGHTSKY_SYSTEMD_USR_UNITDIR \"${NIGHTSKY_SYSTEMD_USR_UNITDIR}\")
  set(NIGHTSKY_DOCDIR \"${CMAKE_INSTALL_DOCDIR}\")
  set(NIGHTSKY_SYSCONFDIR \"${CMAKE_INSTALL_SYSCONFDIR}\")")
install(SCRIPT ${CMAKE_CURRENT_LIST_DIR}/nightsky_unit.cmake)
install(CODE "unset(NIGHTSKY_UNIT_INSTALLING)")
install(FILES ${PROJECT_SOURCE_DIR}/systemd/nightsky.sysusers
        DESTINATION ${NIGHTSKY_SYSUSERSDIR} RENAME nightsky.conf)

# ---- The Debian package
# The default is the identity the project's commits are made with; a package published
# elsewhere sets its own (-DNIGHTSKY_PACKAGE_MAINTAINER="Name <address>").
set(NIGHTSKY_PACKAGE_MAINTAINER
    "nightsky maintainers <maintainers@users.noreply.nightsky.example>"
    CACHE STRING "Maintainer field of the Debian package")
# The earlier default (a localhost address, which lintian rejects) in an existing build's cache.
if(NIGHTSKY_PACKAGE_MAINTAINER STREQUAL "nightsky maintainers <nightsky@localhost>")
  set(NIGHTSKY_PACKAGE_MAINTAINER
      "nightsky maintainers <maintainers@users.noreply.nightsky.example>"
      CACHE STRING "Maintainer field of the Debian package" FORCE)
endif()
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME nightsky)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "${NIGHTSKY_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "star-tracker relative accuracy from the night sky")
# One line per line of the control file (at most 80 columns, as lintian wants); CPack indents
# them by one space.
string(CONCAT CPACK_PACKAGE_DESCRIPTION
    "nightsky measures a star tracker's relative accuracy by watching the night\n"
    "sky from a fixed mount: the service nightskyd polls a Sinclair ST-16RT2 over\n"
    "RS-485, records every byte of the link and publishes rolling accuracy\n"
    "figures. nightskyctl queries it, nightsky-replay and nightsky-report turn\n"
    "captures into figures and a morning report, nightsky-sim simulates the\n"
    "tracker.")
# Debian's changelog (compressed, as for a native package) and machine-readable copyright file.
configure_file(${CMAKE_CURRENT_LIST_DIR}/debian/changelog.in
               ${PROJECT_BINARY_DIR}/debian/changelog @ONLY)
find_program(NIGHTSKY_GZIP_CHANGELOG gzip REQUIRED)
add_custom_command(
  OUTPUT ${PROJECT_BINARY_DIR}/debian/changelog.gz
  COMMAND ${NIGHTSKY_GZIP_CHANGELOG} -9nc ${PROJECT_BINARY_DIR}/debian/changelog
          > ${PROJECT_BINARY_DIR}/debian/changelog.gz
  DEPENDS ${PROJECT_BINARY_DIR}/debian/changelog
  COMMENT "Debian changelog"
  VERBATIM)
add_custom_target(nightsky_debian_changelog ALL DEPENDS ${PROJECT_BINARY_DIR}/debian/changelog.gz)
install(FILES ${PROJECT_BINARY_DIR}/debian/changelog.gz ${CMAKE_CURRENT_LIST_DIR}/debian/copyright
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
set(CPACK_SET_DESTDIR ON)
set(CPACK_INSTALL_PREFIX /usr)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_INSTALL_DEFAULT_DIRECTORY_PERMISSIONS
    OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # nightsky_<version>_<arch>.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# Depends from the shared libraries the programs link (dpkg-shlibdeps, from dpkg-dev).
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# postinst creates the user with systemd-sysusers (what dh_installsysusers depends on).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd | systemd-standalone-sysusers | systemd-sysusers")
# The time tags are only as good as the clock (docs/clock.md).
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "chrony")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "gpsd, pps-tools")
# dpkg keeps an edited configuration file across upgrades only when it is listed as a conffile.
nightsky_install_dir(nightsky_package_etc "${CPACK_PACKAGING_INSTALL_PREFIX}"
                     "${CMAKE_INSTALL_SYSCONFDIR}" SYSCONF)
set(NIGHTSKY_PACKAGE_CONFIG "${nightsky_package_etc}/nightsky/nightsky.toml")
configure_file(${CMAKE_CURRENT_LIST_DIR}/debian/conffiles.in
               ${PROJECT_BINARY_DIR}/debian/conffiles @ONLY)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    ${PROJECT_BINARY_DIR}/debian/conffiles
    ${CMAKE_CURRENT_LIST_DIR}/debian/postinst
    ${CMAKE_CURRENT_LIST_DIR}/debian/prerm
    ${CMAKE_CURRENT_LIST_DIR}/debian/postrm)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)
