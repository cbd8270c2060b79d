# sim/scene: synthetic forward-view scenes with ground truth, and the levelscan-scene tool.
add_library(levelscan_scene
  src/scene_geometry.cpp
  src/ray_caster.cpp
  src/visible_area.cpp
  src/random_scene.cpp
)
add_library(levelscan::scene ALIAS levelscan_scene)
set_target_properties(levelscan_scene PROPERTIES EXPORT_NAME scene OUTPUT_NAME levelscan_scene)
target_include_directories(levelscan_scene PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_scene PUBLIC levelscan::core Eigen3::Eigen)
levelscan_warnings(levelscan_scene)
install(TARGETS levelscan_scene EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The command-line tool writes through the pointio library (PCD/PLY/XYZ by extension).
find_package(CLI11 CONFIG QUIET)
find_package(nlohmann_json QUIET)
if(TARGET levelscan::pointio AND CLI11_FOUND AND nlohmann_json_FOUND)
  add_executable(levelscan-scene tools/levelscan_scene_main.cpp)
  target_link_libraries(levelscan-scene PRIVATE levelscan::scene levelscan::pointio CLI11::CLI11
    nlohmann_json::nlohmann_json)
  levelscan_warnings(levelscan-scene)
  install(TARGETS levelscan-scene RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
else()
  message(STATUS "levelscan-scene not built: needs levelscan::pointio, CLI11 and nlohmann_json")
endif()
