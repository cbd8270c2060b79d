# The forward view (core) against the scene generator's ground truth (sim/scene).
add_executable(test_forward test_forward_sweep.cpp)
target_link_libraries(test_forward PRIVATE levelscan::core levelscan::scene GTest::gtest_main)
levelscan_warnings(test_forward)
gtest_discover_tests(test_forward DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
