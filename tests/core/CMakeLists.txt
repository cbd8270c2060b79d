add_executable(test_core test_level_scanner.cpp test_bit_image.cpp test_forward_view.cpp
  test_rotated_scan.cpp test_scan_modes.cpp test_sample_tiling.cpp)
target_link_libraries(test_core PRIVATE levelscan::core GTest::gtest_main)
# (the tiling probe is private to core/: its test reads core/src)
target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
levelscan_warnings(test_core)
gtest_discover_tests(test_core DISCOVERY_TIMEOUT 60)

# Replaces the global allocator to prove scans allocate nothing once the workspace exists.
add_executable(test_core_alloc test_no_alloc.cpp)
target_link_libraries(test_core_alloc PRIVATE levelscan::core levelscan::alloc_counter GTest::gtest)
levelscan_warnings(test_core_alloc)
add_test(NAME core_no_allocation COMMAND test_core_alloc)
