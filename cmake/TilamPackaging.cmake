# CPack: a Debian package with the executables and resources (`cpack -G DEB` in the build directory).
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "tilam")
set(CPACK_PACKAGE_VENDOR "TILAM")
set(CPACK_PACKAGE_CONTACT "TILAM maintainers <maintainers@tilam.invalid>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_VERSION "${PROJECT_VERSION}")
set(CPACK_DEBIAN_PACKAGE_SECTION "science")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)  # runtime library dependencies from dpkg-shlibdeps
# ... plus what no library links: the font of tilam study's heat maps (io/heatmap_image.h looks for DejaVu Sans).
set(CPACK_DEBIAN_PACKAGE_DEPENDS "fonts-dejavu-core")
set(CPACK_PACKAGE_DESCRIPTION
    "Command line (tilam), desktop application (tilam-inspector) and robot daemon with a live Foxglove WebSocket stream (tilam-robot) for terrain-inclination-aided 3D localization and mapping of stop-scan-go ground robots.")
include(CPack)
