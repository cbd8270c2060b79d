# tests/candump: candump log parse/format, file reader/writer, and interop with python-can/canplayer.
if(NOT TARGET levelscan::candump)
  return()
endif()
add_executable(test_candump candump_test.cpp)
target_link_libraries(test_candump PRIVATE levelscan::candump GTest::gtest_main)
target_compile_definitions(test_candump PRIVATE
  LEVELSCAN_CANDUMP_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
levelscan_warnings(test_candump)
gtest_discover_tests(test_candump TEST_PREFIX "candump." DISCOVERY_TIMEOUT 60)

find_package(nlohmann_json 3 REQUIRED)
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_executable(candump_write_sample write_sample.cpp)
target_link_libraries(candump_write_sample PRIVATE levelscan::candump nlohmann_json::nlohmann_json)
levelscan_warnings(candump_write_sample)
set(sample_dir ${CMAKE_CURRENT_BINARY_DIR}/sample)
file(MAKE_DIRECTORY ${sample_dir})
add_test(NAME candump.write_sample
  COMMAND candump_write_sample ${sample_dir}/ours.log ${sample_dir}/ours.json)
set_tests_properties(candump.write_sample PROPERTIES FIXTURES_SETUP candump_sample)
# python-can must read what we write and get the same frames (pip install python-can).
add_test(NAME candump.python_can_reads_our_log
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_python_can.py
    ${sample_dir}/ours.log ${sample_dir}/ours.json)
set_tests_properties(candump.python_can_reads_our_log PROPERTIES FIXTURES_REQUIRED candump_sample)
# canplayer needs a CAN socket: on a kernel without PF_CAN (or without the log's interfaces) it
# cannot start, and the test is skipped; where vcan exists (the HIL VM) it must replay the log.
find_program(CANPLAYER canplayer)
if(CANPLAYER)
  add_test(NAME candump.canplayer_replays_our_log
    COMMAND ${CANPLAYER} -I ${sample_dir}/ours.log -t vcan0=vcan0 vcan0=can1 vcan0=can-fd_long0)
  set_tests_properties(candump.canplayer_replays_our_log PROPERTIES
    FIXTURES_REQUIRED candump_sample
    SKIP_REGULAR_EXPRESSION "Address family not supported;No such device")
endif()
