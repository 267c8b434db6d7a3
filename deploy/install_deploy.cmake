# Install-time part of deploy/packaging.cmake (run by `cmake --install` and by CPack, through
# install(SCRIPT)). The systemd units name their programs and config by absolute path, and
# only at install time is the prefix known (`--prefix`, CPack's /usr), so the units are
# written here: /usr/bin -> <prefix>/bin, /etc/roomcast -> <sysconfdir>/roomcast,
# /usr/share/doc/roomcast -> <prefix>/share/doc/roomcast. The example config goes to
# <sysconfdir>/roomcast with the GNU rule: prefix /usr (or /) -> /etc, /opt/X -> /etc/opt/X,
# else <prefix>/etc.
# Inputs (set by packaging.cmake's install(CODE)): ROOMCAST_DEPLOY_DIR, ROOMCAST_SOURCE_DIR,
# ROOMCAST_DEPLOY_WORK_DIR, ROOMCAST_BINDIR_REL, ROOMCAST_DOCDIR_REL, ROOMCAST_UNITDIR_REL.

set(_prefix "${CMAKE_INSTALL_PREFIX}")
string(REGEX REPLACE "/+$" "" _prefix "${_prefix}")
if(_prefix STREQUAL "" OR _prefix STREQUAL "/usr")
  set(_sysconf "/etc")
elseif(_prefix MATCHES "^/opt/")
  set(_sysconf "/etc${_prefix}")
else()
  set(_sysconf "${_prefix}/etc")
endif()
set(_bindir "${_prefix}/${ROOMCAST_BINDIR_REL}")
set(_docdir "${_prefix}/${ROOMCAST_DOCDIR_REL}")

file(MAKE_DIRECTORY "${ROOMCAST_DEPLOY_WORK_DIR}")
foreach(_unit IN ITEMS roomcast-editor.service roomcast-worker@.service)
  file(READ "${ROOMCAST_DEPLOY_DIR}/systemd/${_unit}" _text)
  string(REPLACE "/usr/share/doc/roomcast" "${_docdir}" _text "${_text}")
  string(REPLACE "/usr/bin/" "${_bindir}/" _text "${_text}")
  string(REPLACE "/etc/roomcast" "${_sysconf}/roomcast" _text "${_text}")
  file(WRITE "${ROOMCAST_DEPLOY_WORK_DIR}/${_unit}" "${_text}")
  file(INSTALL DESTINATION "${_prefix}/${ROOMCAST_UNITDIR_REL}" TYPE FILE
       PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ
       FILES "${ROOMCAST_DEPLOY_WORK_DIR}/${_unit}")
endforeach()

# Example configuration: never the live files (room.yaml, worker-ID.env), so an upgrade or a
# second install never overwrites a room's settings.
file(INSTALL DESTINATION "${_sysconf}/roomcast" TYPE FILE
     PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ
     FILES "${ROOMCAST_DEPLOY_DIR}/config/worker-cam1.env.example"
           "${ROOMCAST_DEPLOY_DIR}/config/editor.env.example")
file(INSTALL DESTINATION "${_sysconf}/roomcast" TYPE FILE
     PERMISSIONS OWNER_READ OWNER_WRITE GROUP_READ WORLD_READ
     FILES "${ROOMCAST_SOURCE_DIR}/config/classroom.yaml" RENAME room.yaml.example)
