# roomcast deployment: install rules for the systemd units, the example configuration in
# /etc/roomcast and the docs, and the CPack Debian package. Included at the end of the
# top-level CMakeLists.txt (the programs install themselves: install(TARGETS ...) in their
# folders).
#   cmake --install build/release --prefix /usr/local      # or DESTDIR=... --prefix /usr
#   (cd build/release && cpack -G DEB)                      # roomcast_<version>_<arch>.deb
include(GNUInstallDirs)

set(ROOMCAST_DEPLOY_DIR "${CMAKE_CURRENT_LIST_DIR}")

# Units (with the install prefix's paths) and /etc/roomcast examples: written at install time,
# see install_deploy.cmake.
install(CODE "
  set(ROOMCAST_DEPLOY_DIR \"${ROOMCAST_DEPLOY_DIR}\")
  set(ROOMCAST_SOURCE_DIR \"${CMAKE_SOURCE_DIR}\")
  set(ROOMCAST_DEPLOY_WORK_DIR \"${CMAKE_BINARY_DIR}/deploy-install\")
  set(ROOMCAST_BINDIR_REL \"${CMAKE_INSTALL_BINDIR}\")
  set(ROOMCAST_DOCDIR_REL \"${CMAKE_INSTALL_DATAROOTDIR}/doc/roomcast\")
  set(ROOMCAST_UNITDIR_REL \"lib/systemd/system\")")
install(SCRIPT "${ROOMCAST_DEPLOY_DIR}/install_deploy.cmake")

# The system user and group roomcast-input (systemd-sysusers), /dev/uinput for that group, the
# uinput module at boot.
# systemd, udev and modules-load read /usr/lib and /etc only: with another prefix run
#   systemd-sysusers <prefix>/lib/sysusers.d/roomcast.conf
# and copy the udev rule to /etc/udev/rules.d (deploy/README.md).
install(FILES "${ROOMCAST_DEPLOY_DIR}/systemd/roomcast.sysusers"
        DESTINATION lib/sysusers.d RENAME roomcast.conf)
install(FILES "${ROOMCAST_DEPLOY_DIR}/systemd/60-roomcast-uinput.rules" DESTINATION lib/udev/rules.d)
install(FILES "${ROOMCAST_DEPLOY_DIR}/systemd/roomcast-modules.conf"
        DESTINATION lib/modules-load.d RENAME roomcast.conf)

# Docs (README.md itself is installed by the top-level CMakeLists.txt): the deployment notes
# and the wire contract, whose header documents the handshake for client writers.
install(FILES "${ROOMCAST_DEPLOY_DIR}/README.md" DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/roomcast
        RENAME deploy.md)
install(FILES "${CMAKE_SOURCE_DIR}/proto/roomcast.proto" DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/roomcast)
# The licences: roomcast's own (Apache-2.0) and, in Debian's copyright format, those of the
# libraries the programs link (deploy/debian/copyright says what that means for the binaries).
install(FILES "${CMAKE_SOURCE_DIR}/LICENSE" "${ROOMCAST_DEPLOY_DIR}/debian/copyright"
        DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/roomcast)

# CPack: one Debian package, roomcast_<version>_<arch>.deb, prefix /usr (so /etc/roomcast).
set(ROOMCAST_PACKAGE_MAINTAINER "roomcast developers <roomcast@localhost>"
    CACHE STRING "Maintainer field of the Debian package (Name <email>)")
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME roomcast)
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_PACKAGE_VENDOR roomcast)
set(CPACK_PACKAGE_CONTACT "${ROOMCAST_PACKAGE_MAINTAINER}")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "automatic multi-camera lecture capture with a handheld pointer")
string(CONCAT CPACK_PACKAGE_DESCRIPTION
    "roomcast films a lecturer with several cameras: one worker per camera tracks the person, "
    "the editor picks the best view and serves the edited programme as MJPEG (dashboard, "
    "/stream.mjpg for VLC, ffplay or OBS) and records it in segments; a handheld camera "
    "moves the lecture PC's pointer. Ships roomcast-editor.service, "
    "roomcast-worker@.service and an example room in /etc/roomcast.")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${ROOMCAST_PACKAGE_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_SECTION video)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
# Library dependencies come from dpkg-shlibdeps on the programs; these are the rest.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "systemd")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "opencv-data")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "ffmpeg, vlc")
set(ROOMCAST_DEB_CONFFILES "${CMAKE_BINARY_DIR}/deploy-package/conffiles")
file(WRITE "${ROOMCAST_DEB_CONFFILES}" "/etc/roomcast/room.yaml.example\n/etc/roomcast/worker-cam1.env.example\n"
     "/etc/roomcast/editor.env.example\n")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${ROOMCAST_DEPLOY_DIR}/debian/postinst" "${ROOMCAST_DEPLOY_DIR}/debian/prerm"
    "${ROOMCAST_DEPLOY_DIR}/debian/postrm" "${ROOMCAST_DEB_CONFFILES}")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
set(CPACK_SOURCE_GENERATOR TGZ)
set(CPACK_SOURCE_IGNORE_FILES "/build/;/\\\\.git/;/\\\\.cache/")
include(CPack)
