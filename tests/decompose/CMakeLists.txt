# The decomposition over orientations (core/decompose) and its threaded driver (sim/decompose_mt).
if(NOT TARGET levelscan::decompose_mt)
  add_subdirectory(${PROJECT_SOURCE_DIR}/sim/decompose_mt ${CMAKE_BINARY_DIR}/sim/decompose_mt)
endif()

add_executable(test_decompose test_decompose.cpp test_decompose_scenes.cpp)
target_link_libraries(test_decompose PRIVATE levelscan::core levelscan::decompose_mt GTest::gtest_main)
if(TARGET levelscan::pointio)
  target_link_libraries(test_decompose PRIVATE levelscan::pointio)
  target_compile_definitions(test_decompose PRIVATE LEVELSCAN_HAVE_POINTIO=1)
endif()
target_compile_definitions(test_decompose PRIVATE
  LEVELSCAN_DECOMPOSE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
levelscan_warnings(test_decompose)
gtest_discover_tests(test_decompose TEST_PREFIX "decompose." DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS decompose TIMEOUT 300)

# Replaces the global allocator to prove a whole decomposition allocates nothing after the
# workspace exists.
add_executable(test_decompose_alloc test_decompose_no_alloc.cpp)
target_link_libraries(test_decompose_alloc PRIVATE levelscan::core levelscan::alloc_counter
  GTest::gtest)
levelscan_warnings(test_decompose_alloc)
add_test(NAME decompose.no_allocation COMMAND test_decompose_alloc)
set_tests_properties(decompose.no_allocation PROPERTIES LABELS decompose TIMEOUT 300)

# The `levelscan decompose` command on a generated paper-like cloud written as a PCD in cm.
find_package(nlohmann_json 3 QUIET)
if(TARGET levelscan AND TARGET levelscan::pointio AND nlohmann_json_FOUND)
  add_executable(test_decompose_cli test_decompose_cli.cpp)
  target_link_libraries(test_decompose_cli PRIVATE levelscan::core levelscan::pointio
    nlohmann_json::nlohmann_json GTest::gtest_main)
  target_compile_definitions(test_decompose_cli PRIVATE
    LEVELSCAN_CLI="$<TARGET_FILE:levelscan>"
    LEVELSCAN_SCRATCH_DIR="${CMAKE_CURRENT_BINARY_DIR}/cli_scratch")
  add_dependencies(test_decompose_cli levelscan)
  levelscan_warnings(test_decompose_cli)
  gtest_discover_tests(test_decompose_cli TEST_PREFIX "decompose.cli." DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS decompose TIMEOUT 300)
endif()
