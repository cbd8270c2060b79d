# Header-only shared bus types: CanFrame and Clock.
add_library(levelscan_bus INTERFACE)
add_library(levelscan::bus ALIAS levelscan_bus)
set_target_properties(levelscan_bus PROPERTIES EXPORT_NAME bus)
target_include_directories(levelscan_bus INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
install(TARGETS levelscan_bus EXPORT levelscanTargets)
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
