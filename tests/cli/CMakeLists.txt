# tests/cli: the `levelscan` command (sim/tools): its pieces, the built program run on the bundled
# scans and on bad input, and `levelscan record` logs read by python-can and decoded by the codec.
if(NOT TARGET levelscan)
  return()
endif()
find_package(nlohmann_json 3 REQUIRED)
find_package(PNG REQUIRED)

add_executable(test_cli_pieces pieces_test.cpp)
target_link_libraries(test_cli_pieces PRIVATE levelscan_cli GTest::gtest_main)
levelscan_warnings(test_cli_pieces)
gtest_discover_tests(test_cli_pieces TEST_PREFIX "cli." DISCOVERY_TIMEOUT 60)

add_executable(test_cli_command command_test.cpp)
target_link_libraries(test_cli_command PRIVATE levelscan::pointio levelscan::candump
  levelscan::protocol nlohmann_json::nlohmann_json PNG::PNG GTest::gtest_main)
target_compile_definitions(test_cli_command PRIVATE
  LEVELSCAN_EXE="$<TARGET_FILE:levelscan>"
  LEVELSCAN_DATA_DIR="${PROJECT_SOURCE_DIR}/sim/data")
add_dependencies(test_cli_command levelscan)
levelscan_warnings(test_cli_command)
gtest_discover_tests(test_cli_command TEST_PREFIX "cli." DISCOVERY_TIMEOUT 60)

# record -> python-can reads the log -> the protocol codec decodes what python-can read.
add_executable(cli_decode_frames decode_frames.cpp)
target_link_libraries(cli_decode_frames PRIVATE levelscan::protocol levelscan::pointio
  nlohmann_json::nlohmann_json)
levelscan_warnings(cli_decode_frames)
find_package(Python3 COMPONENTS Interpreter REQUIRED)
set(cli_work ${CMAKE_CURRENT_BINARY_DIR}/work)
file(MAKE_DIRECTORY ${cli_work})
set(cli_dbc ${PROJECT_SOURCE_DIR}/drivers/protocol/levelscan.dbc)

# One chain per log: name, log file (made by `record` when RECORD_ARGS are given), point file.
function(cli_log_chain name log points)
  set(record_args ${ARGN})
  set(fixture cli_log_${name})
  if(record_args)
    add_test(NAME cli.record_${name}
      COMMAND levelscan record ${points} --out ${log} ${record_args})
    set_tests_properties(cli.record_${name} PROPERTIES FIXTURES_SETUP ${fixture}_log)
  endif()
  add_test(NAME cli.python_can_reads_${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_log_python_can.py
      ${log} ${cli_work}/${name}.frames.json)
  set_tests_properties(cli.python_can_reads_${name} PROPERTIES
    FIXTURES_SETUP ${fixture}_frames SKIP_RETURN_CODE 77
    ENVIRONMENT "LEVELSCAN_DBC=${cli_dbc}")
  if(record_args)
    set_tests_properties(cli.python_can_reads_${name} PROPERTIES FIXTURES_REQUIRED ${fixture}_log)
  endif()
  add_test(NAME cli.codec_decodes_${name}
    COMMAND cli_decode_frames ${cli_work}/${name}.frames.json ${points})
  set_tests_properties(cli.codec_decodes_${name} PROPERTIES FIXTURES_REQUIRED ${fixture}_frames)
endfunction()

set(data ${PROJECT_SOURCE_DIR}/sim/data)
cli_log_chain(recorded_classic ${cli_work}/office_door_flush.log ${data}/office_door_flush.pcd --quiet)
cli_log_chain(recorded_fd ${cli_work}/office_door_flush.fd.log ${data}/office_door_flush.pcd --fd --quiet)
# The logs shipped in sim/data must still be the recordings of the scans beside them.
file(GLOB cli_shipped_logs ${data}/*.log)
foreach(log ${cli_shipped_logs})
  get_filename_component(base ${log} NAME)
  string(REGEX REPLACE "(\\.fd)?\\.log$" "" stem ${base})
  string(REPLACE "." "_" tag ${base})
  if(EXISTS ${data}/${stem}.pcd)
    cli_log_chain(shipped_${tag} ${log} ${data}/${stem}.pcd)
  endif()
endforeach()
