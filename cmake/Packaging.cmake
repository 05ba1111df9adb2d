# Desktop integration and the Debian package (`cpack -G DEB` in the build folder).
# The package holds lobe-studio and lobe; its library dependencies come from
# dpkg-shlibdeps, the rest (Mesa's GL drivers, Qt's platform plugins, the fonts of
# `lobe report`'s PNGs) are listed here.
include(GNUInstallDirs)
set(LOBE_APP_ID org.lobestudio.LobeStudio)
if(LOBE_BUILD_GUI)
  install(FILES ${CMAKE_SOURCE_DIR}/packaging/${LOBE_APP_ID}.desktop
          DESTINATION ${CMAKE_INSTALL_DATADIR}/applications)
  install(FILES ${CMAKE_SOURCE_DIR}/packaging/${LOBE_APP_ID}.metainfo.xml
          DESTINATION ${CMAKE_INSTALL_DATADIR}/metainfo)
  install(FILES ${CMAKE_SOURCE_DIR}/packaging/${LOBE_APP_ID}.mime.xml
          DESTINATION ${CMAKE_INSTALL_DATADIR}/mime/packages RENAME ${LOBE_APP_ID}.xml)
  install(FILES ${CMAKE_SOURCE_DIR}/resources/icons/lobe-studio.svg
          DESTINATION ${CMAKE_INSTALL_DATADIR}/icons/hicolor/scalable/apps
          RENAME ${LOBE_APP_ID}.svg)
endif()

set(CPACK_PACKAGE_NAME lobe-studio)
set(CPACK_PACKAGE_VENDOR "Lobe Studio")
set(CPACK_PACKAGE_CONTACT "Lobe Studio developers <dev@lobestudio.org>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "BTF material fitting with spherical Gaussian lobes, and export for real-time engines")
set(CPACK_PACKAGE_DESCRIPTION
    "Lobe Studio fits every texel of a measured bidirectional texture function with a sum of\n\
products of spherical Gaussians (optimized parameterization, hierarchical fitting), shows\n\
raw, fitted and difference slices, and exports parameter textures and shader code for\n\
engines. lobe-studio is the Qt6 desktop application; lobe is the command-line tool.")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# dpkg-shlibdeps adds the shared libraries linked in (OpenImageIO, TBB, Cairo, Qt, ...); these
# are what it cannot see: the GL driver, the plots' font and the Qt platform plugins.
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libgl1-mesa-dri, libegl-mesa0, fonts-dejavu-core")
if(LOBE_BUILD_GUI)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", qt6-qpa-plugins")
endif()
if(LOBE_NATIVE)
  message(STATUS "Packaging: LOBE_NATIVE is ON, so a .deb built here runs only on CPUs with this "
                 "machine's instruction set; configure with -DLOBE_NATIVE=OFF to distribute it")
endif()
include(CPack)
