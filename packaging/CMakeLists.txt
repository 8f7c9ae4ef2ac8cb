# Installation layout and CPack: a .deb and a portable tarball (`cpack --config build/CPackConfig.cmake`).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/resources/samples DESTINATION share/retarget-studio)
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/README.md DESTINATION share/doc/retarget-studio)

set(CPACK_PACKAGE_NAME retarget-studio)
set(CPACK_PACKAGE_VENDOR "Retarget Studio developers")
set(CPACK_PACKAGE_CONTACT "Retarget Studio developers <retarget-studio@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "Content-aware image retargeting by texture synthesis")
set(CPACK_RESOURCE_FILE_LICENSE ${PROJECT_SOURCE_DIR}/LICENSE)
set(CPACK_GENERATOR DEB TGZ)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_SECTION graphics)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
include(CPack)
