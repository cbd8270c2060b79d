add_executable(test_pointio
  test_roundtrip.cpp
  test_readers.cpp
  test_malformed.cpp
  test_lzf.cpp
  test_room_scan.cpp
)
target_link_libraries(test_pointio PRIVATE levelscan::pointio GTest::gtest GTest::gtest_main)
target_compile_definitions(test_pointio PRIVATE
  LEVELSCAN_POINTIO_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
levelscan_warnings(test_pointio)
gtest_discover_tests(test_pointio TEST_PREFIX "pointio." PROPERTIES LABELS pointio)
