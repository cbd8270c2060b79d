# core/: the fixed-memory level-scan engine. Eigen and the C++17 standard library only.
add_library(levelscan_core
  src/level/scanner.cpp
  src/level/levels.cpp
  src/level/images.cpp
  src/level/stats.cpp
  src/bit_image.cpp
  src/forward/view.cpp
  src/forward/sampling.cpp
  src/forward/align.cpp
  src/forward/wall_fit.cpp
  src/forward/corners.cpp
  src/forward/parts.cpp
  src/forward/leaf.cpp
  src/forward/opening.cpp
  src/decompose.cpp
  src/sample_tiling.cpp
)
add_library(levelscan::core ALIAS levelscan_core)
set_target_properties(levelscan_core PROPERTIES EXPORT_NAME core OUTPUT_NAME levelscan_core)
target_include_directories(levelscan_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# (src/ for the private headers the modules share: forward/internal.hpp, sample_cells.hpp)
target_include_directories(levelscan_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(levelscan_core PUBLIC Eigen3::Eigen)
levelscan_warnings(levelscan_core)
levelscan_no_exceptions(levelscan_core)
# Nothing reads errno: sqrt then needs no domain check and its loops vectorize (IEEE, same bits).
target_compile_options(levelscan_core PRIVATE -fno-math-errno)
install(TARGETS levelscan_core EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
