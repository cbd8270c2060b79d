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
  LEVELSCAN_SCENE_EXE="$<TARGET_FILE:levelscan-scene>"
  LEVELSCAN_DATA_DIR="${PROJECT_SOURCE_DIR}/sim/data")
add_dependencies(test_cli_command levelscan levelscan-scene)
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

# One chain per log: python-can reads it, the protocol codec decodes what python-can read and
# must give back the point file's points within 1 mm.
function(cli_log_chain name log points)
  set(fixture cli_log_${name})
  add_test(NAME cli.python_can_reads_${name}
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_log_python_can.py
      ${log} ${cli_work}/${name}.frames.json)
  set_tests_properties(cli.python_can_reads_${name} PROPERTIES
    FIXTURES_SETUP ${fixture} SKIP_RETURN_CODE 77 ENVIRONMENT "LEVELSCAN_DBC=${cli_dbc}")
  add_test(NAME cli.codec_decodes_${name}
    COMMAND cli_decode_frames ${cli_work}/${name}.frames.json ${points})
  set_tests_properties(cli.codec_decodes_${name} PROPERTIES FIXTURES_REQUIRED ${fixture})
endfunction()

# The logs shipped in sim/data: `levelscan record` with the README's arguments (classic, or
# --fd for <name>.fd.log) must write them byte for byte, and they must read back as above.
set(data ${PROJECT_SOURCE_DIR}/sim/data)
file(GLOB cli_shipped_logs ${data}/*.log)
foreach(log ${cli_shipped_logs})
  get_filename_component(base ${log} NAME)
  string(REGEX REPLACE "(\\.fd)?\\.log$" "" stem ${base})
  string(REPLACE "." "_" tag ${base})
  if(NOT EXISTS ${data}/${stem}.pcd)
    continue()
  endif()
  set(args)
  if(base MATCHES "\\.fd\\.log$")
    set(args --fd)
  endif()
  add_test(NAME cli.record_reproduces_${tag}
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:levelscan> -DPOINTS=${data}/${stem}.pcd
      -DWANT=${log} -DOUT=${cli_work}/${base} "-DARGS=${args}"
      -P ${CMAKE_CURRENT_SOURCE_DIR}/record_and_compare.cmake)
  cli_log_chain(shipped_${tag} ${log} ${data}/${stem}.pcd)
endforeach()
# canplayer must replay our logs; it needs a CAN socket and the interfaces, so on a kernel
# without PF_CAN or vcan (this machine) the test is skipped; in the HIL VM it must pass. With
# its recorded timing (3 s): replaying as fast as possible can overrun a socket buffer.
find_program(CANPLAYER canplayer)
if(CANPLAYER AND EXISTS ${data}/office_door_flush.fd.log)
  add_test(NAME cli.canplayer_replays_shipped_fd_log
    COMMAND ${CANPLAYER} -I ${data}/office_door_flush.fd.log vcan0=can0)
  set_tests_properties(cli.canplayer_replays_shipped_fd_log PROPERTIES
    SKIP_REGULAR_EXPRESSION "Address family not supported;No such device")
endif()
# A log with another node and base id, FD without BRS, read back the same way.
add_test(NAME cli.record_node5_fd
  COMMAND levelscan record ${data}/blank_wall.pcd --out ${cli_work}/node5.fd.log --fd --no-brs
    --node 5 --base-id 0x200 --iface vcan1 --quiet)
set_tests_properties(cli.record_node5_fd PROPERTIES FIXTURES_SETUP cli_node5_log)
add_test(NAME cli.python_can_reads_node5_fd
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_log_python_can.py
    ${cli_work}/node5.fd.log ${cli_work}/node5.frames.json --base-id 0x2A0)
set_tests_properties(cli.python_can_reads_node5_fd PROPERTIES
  FIXTURES_REQUIRED cli_node5_log SKIP_RETURN_CODE 77)
