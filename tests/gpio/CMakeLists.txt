# tests/gpio/: the GPIO interfaces, their fakes, the libgpiod backend failing cleanly without
# hardware, and the kernel test that needs a gpio-sim chip (skipped unless its env vars are set).
add_executable(test_gpio
  test_gpio.cpp
  $<$<TARGET_EXISTS:levelscan_gpiod>:test_gpiod_open.cpp>)
target_link_libraries(test_gpio PRIVATE levelscan::gpio_fake levelscan::alloc_counter
  GTest::gtest_main $<TARGET_NAME_IF_EXISTS:levelscan::gpiod>)
levelscan_warnings(test_gpio)
gtest_discover_tests(test_gpio TEST_PREFIX "gpio.")

if(TARGET levelscan_gpiod)
  add_executable(test_gpio_kernel test_gpio_kernel.cpp)
  target_link_libraries(test_gpio_kernel PRIVATE levelscan::gpiod levelscan::alloc_counter
    GTest::gtest_main)
  levelscan_warnings(test_gpio_kernel)
  gtest_discover_tests(test_gpio_kernel TEST_PREFIX "gpio_kernel.")
endif()
