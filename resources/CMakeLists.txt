# Desktop integration and shared resources, installed with the executables.
install(FILES tilam-inspector.desktop DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
install(FILES tilam-inspector.svg DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps)
install(FILES ${PROJECT_SOURCE_DIR}/packaging/io.github.tilam.inspector.metainfo.xml
        DESTINATION ${CMAKE_INSTALL_DATADIR}/metainfo)
