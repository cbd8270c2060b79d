# sim/decompose_mt: the decomposition (core/decompose) over several threads, for host tools.
# core knows nothing of threads; this splits the orientations over std::threads, one core
# workspace each, and merges them so the result is the same for any thread count.
add_library(levelscan_decompose_mt src/parallel_decomposer.cpp)
add_library(levelscan::decompose_mt ALIAS levelscan_decompose_mt)
set_target_properties(levelscan_decompose_mt PROPERTIES EXPORT_NAME decompose_mt
  OUTPUT_NAME levelscan_decompose_mt)
target_include_directories(levelscan_decompose_mt PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_decompose_mt PUBLIC levelscan::core Threads::Threads)
levelscan_warnings(levelscan_decompose_mt)
install(TARGETS levelscan_decompose_mt EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
