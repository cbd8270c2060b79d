add_executable(levelscan_scene_tests
  scene_geometry_test.cpp
  truth_test.cpp
  generate_test.cpp
)
target_link_libraries(levelscan_scene_tests PRIVATE levelscan::scene GTest::gtest GTest::gtest_main)
levelscan_warnings(levelscan_scene_tests)
gtest_discover_tests(levelscan_scene_tests TEST_PREFIX "scene." DISCOVERY_TIMEOUT 60)
