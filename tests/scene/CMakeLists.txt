add_executable(levelscan_scene_tests
  scene_geometry_test.cpp
  truth_test.cpp
  generate_test.cpp
  window_test.cpp
)
target_link_libraries(levelscan_scene_tests PRIVATE levelscan::scene GTest::gtest GTest::gtest_main)
levelscan_warnings(levelscan_scene_tests)
gtest_discover_tests(levelscan_scene_tests TEST_PREFIX "scene." DISCOVERY_TIMEOUT 60)

# The shipped recordings under sim/data/ (needs the levelscan-scene tool and pointio).
find_package(nlohmann_json QUIET)
if(TARGET levelscan-scene AND TARGET levelscan::pointio AND nlohmann_json_FOUND)
  add_executable(levelscan_scene_recorded_tests recorded_scans_test.cpp)
  target_link_libraries(levelscan_scene_recorded_tests PRIVATE levelscan::pointio
    nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/recorded_scratch)
  target_compile_definitions(levelscan_scene_recorded_tests PRIVATE
    LEVELSCAN_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../sim/data"
    LEVELSCAN_SCENE_TOOL="$<TARGET_FILE:levelscan-scene>"
    LEVELSCAN_SCRATCH_DIR="${CMAKE_CURRENT_BINARY_DIR}/recorded_scratch")
  add_dependencies(levelscan_scene_recorded_tests levelscan-scene)
  levelscan_warnings(levelscan_scene_recorded_tests)
  gtest_discover_tests(levelscan_scene_recorded_tests TEST_PREFIX "scene." DISCOVERY_TIMEOUT 60)
endif()
