# sim/pointio: point-cloud files (PCD, PLY, XYZ/CSV) for the host side.
add_library(levelscan_pointio
  src/point_io.cpp
  src/pcd_reader.cpp
  src/ply_reader.cpp
  src/text_reader.cpp
  src/writers.cpp
  src/lzf.cpp
)
add_library(levelscan::pointio ALIAS levelscan_pointio)
set_target_properties(levelscan_pointio PROPERTIES EXPORT_NAME pointio OUTPUT_NAME levelscan_pointio)
target_include_directories(levelscan_pointio PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_pointio PUBLIC levelscan::core)
levelscan_warnings(levelscan_pointio)
install(TARGETS levelscan_pointio EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
