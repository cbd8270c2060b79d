# tests/can/: the CAN interface, its fake, the SocketCAN translation (pure, runs anywhere), and the
# kernel test that needs a real vcan interface (skipped unless LEVELSCAN_TEST_CAN_IFACE is set).
add_executable(test_can
  test_can_bus.cpp
  test_fake_can_bus.cpp
  $<$<TARGET_EXISTS:levelscan_socketcan>:test_socketcan_codec.cpp>
  $<$<TARGET_EXISTS:levelscan_socketcan>:test_socketcan_open.cpp>)
target_link_libraries(test_can PRIVATE levelscan::can_fake levelscan::alloc_counter
  GTest::gtest_main $<TARGET_NAME_IF_EXISTS:levelscan::socketcan>)
levelscan_warnings(test_can)
gtest_discover_tests(test_can TEST_PREFIX "can.")

if(TARGET levelscan_socketcan)
  add_executable(test_can_kernel test_can_kernel.cpp)
  target_link_libraries(test_can_kernel PRIVATE levelscan::socketcan levelscan::alloc_counter
    GTest::gtest_main)
  levelscan_warnings(test_can_kernel)
  gtest_discover_tests(test_can_kernel TEST_PREFIX "can_kernel.")
endif()
