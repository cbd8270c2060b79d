# tests/replay: sim/replay's log replay and fault injector, and the firmware under injected faults
# over many seeds (issue 8).
if(NOT TARGET levelscan::replay OR NOT TARGET levelscan_fw_test_support)
  return()
endif()
add_executable(test_replay replay_test.cpp fault_replay_test.cpp)
target_link_libraries(test_replay PRIVATE levelscan::replay levelscan_fw_test_support
  GTest::gtest_main)
levelscan_warnings(test_replay)
gtest_discover_tests(test_replay TEST_PREFIX "replay." DISCOVERY_TIMEOUT 60)
