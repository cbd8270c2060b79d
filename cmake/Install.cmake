# `cmake --install` puts libraries, headers and programs in place with a package config, so another
# project can find_package(levelscan) and link levelscan::core.
include(CMakePackageConfigHelpers)
install(EXPORT levelscanTargets NAMESPACE levelscan:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/levelscan)
configure_package_config_file(cmake/levelscanConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/levelscanConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/levelscan)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/levelscanConfigVersion.cmake
  COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/levelscanConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/levelscanConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/levelscan)
