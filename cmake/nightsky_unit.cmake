# nightsky@.service from systemd/nightsky@.service.in, with the paths of one installation:
# nightskyd, the documentation and the configuration file. Included at configure time (the unit in
# the build tree, which the tests read) and run at install time (the installed unit, the
# configuration file), because only then is the prefix known for certain: `cmake --install
# --prefix /usr` and the Debian package (CPack installs with DESTDIR and prefix /usr) must get
# /usr/sbin/nightskyd even from a build configured for /usr/local.

# The absolute directory of a GNUInstallDirs relative one under `prefix`, with GNUInstallDirs'
# special case for the system configuration: prefix /usr (the package) keeps it in /etc, and
# /opt/<name> in /etc/opt/<name>.
function(nightsky_install_dir out prefix dir kind)
  if(IS_ABSOLUTE "${dir}")
    set(abs "${dir}")
  elseif(kind STREQUAL "SYSCONF" AND prefix MATCHES "^/usr/?$")
    set(abs "/${dir}")
  elseif(kind STREQUAL "SYSCONF" AND prefix MATCHES "^/opt/([^/]+)/?$")
    set(abs "/${dir}/opt/${CMAKE_MATCH_1}")
  else()
    string(REGEX REPLACE "/$" "" p "${prefix}")
    set(abs "${p}/${dir}")
  endif()
  set(${out} "${abs}" PARENT_SCOPE)
endfunction()

# Sets NIGHTSKY_UNIT_BINDIR (nightskyd's directory, sbin), NIGHTSKY_UNIT_DOCDIR, NIGHTSKY_UNIT_CONFIG (what the template names)
# for `prefix`, and writes the unit to `output`.
function(nightsky_configure_unit template output prefix bindir docdir sysconfdir)
  nightsky_install_dir(NIGHTSKY_UNIT_BINDIR "${prefix}" "${bindir}" BIN)
  nightsky_install_dir(NIGHTSKY_UNIT_DOCDIR "${prefix}" "${docdir}" DOC)
  nightsky_install_dir(etc "${prefix}" "${sysconfdir}" SYSCONF)
  set(NIGHTSKY_UNIT_CONFIG "${etc}/nightsky/nightsky.toml")
  configure_file("${template}" "${output}" @ONLY)
  set(NIGHTSKY_UNIT_CONFIG "${NIGHTSKY_UNIT_CONFIG}" PARENT_SCOPE)
endfunction()

# At install time (install(SCRIPT) with NIGHTSKY_UNIT_TEMPLATE, NIGHTSKY_CONFIG_SOURCE and the
# relative directories set by cmake/packaging.cmake): the unit, and the configuration file the
# unit names unless one is there already, so that reinstalling keeps a configuration someone
# edited (the Debian package marks it a conffile, and dpkg does the same).
if(DEFINED NIGHTSKY_UNIT_INSTALLING)
  # Prefix /usr (the package, `--prefix /usr`): the distribution's own unit directory
  # (pkg-config systemd: /lib/systemd/system on Debian 12); any other prefix: under it.
  if(CMAKE_INSTALL_PREFIX MATCHES "^/usr/?$" AND NIGHTSKY_SYSTEMD_USR_UNITDIR)
    set(unit_dir "${NIGHTSKY_SYSTEMD_USR_UNITDIR}")
  else()
    set(unit_dir "${CMAKE_INSTALL_PREFIX}/${NIGHTSKY_SYSTEMDUNITDIR}")
  endif()
  set(unit "${unit_dir}/nightsky@.service")
  file(MAKE_DIRECTORY "$ENV{DESTDIR}${unit_dir}")
  message(STATUS "Installing: $ENV{DESTDIR}${unit}")
  nightsky_configure_unit("${NIGHTSKY_UNIT_TEMPLATE}" "$ENV{DESTDIR}${unit}"
                          "${CMAKE_INSTALL_PREFIX}" "${NIGHTSKY_SBINDIR}" "${NIGHTSKY_DOCDIR}"
                          "${NIGHTSKY_SYSCONFDIR}")
  file(CHMOD "$ENV{DESTDIR}${unit}" PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
  list(APPEND CMAKE_INSTALL_MANIFEST_FILES "${unit}")

  get_filename_component(config_dir "${NIGHTSKY_UNIT_CONFIG}" DIRECTORY)
  if(EXISTS "$ENV{DESTDIR}${NIGHTSKY_UNIT_CONFIG}")
    message(STATUS "Kept: $ENV{DESTDIR}${NIGHTSKY_UNIT_CONFIG} (already there)")
  else()
    file(INSTALL "${NIGHTSKY_CONFIG_SOURCE}" DESTINATION "${config_dir}"
         PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ)
  endif()
endif()
