# cmake --install puts a usable package in place: a consumer finds and links levelscan::core.
add_test(NAME install_find_package
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(install_find_package PROPERTIES TIMEOUT 300)
