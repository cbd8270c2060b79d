# tests/protocol: the bus contract's codec and scan assembler, and the DBC-vs-code agreement check.
add_executable(test_protocol
  crc32_test.cpp
  codec_test.cpp
  assembler_test.cpp
)
target_link_libraries(test_protocol PRIVATE levelscan::protocol levelscan::alloc_counter GTest::gtest_main)
levelscan_warnings(test_protocol)
gtest_discover_tests(test_protocol TEST_PREFIX "protocol." DISCOVERY_TIMEOUT 60)

# DBC vs code: emit_vectors encodes every message; check_dbc.py decodes them with cantools.
if(TARGET levelscan::candump)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_executable(protocol_emit_vectors emit_vectors.cpp)
  target_link_libraries(protocol_emit_vectors PRIVATE levelscan::protocol levelscan::candump
    nlohmann_json::nlohmann_json)
  levelscan_warnings(protocol_emit_vectors)
  set(vectors_dir ${CMAKE_CURRENT_BINARY_DIR}/vectors)
  file(MAKE_DIRECTORY ${vectors_dir})
  add_test(NAME protocol.emit_vectors
    COMMAND protocol_emit_vectors ${vectors_dir}/protocol.log ${vectors_dir}/protocol.json)
  set_tests_properties(protocol.emit_vectors PROPERTIES FIXTURES_SETUP protocol_vectors)
  # Needs cantools and python-can (pip install cantools python-can).
  add_test(NAME protocol.dbc_agrees_with_codec
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_dbc.py
      --dbc ${PROJECT_SOURCE_DIR}/drivers/protocol/levelscan.dbc
      --log ${vectors_dir}/protocol.log --expect ${vectors_dir}/protocol.json --full-coverage)
  set_tests_properties(protocol.dbc_agrees_with_codec PROPERTIES FIXTURES_REQUIRED protocol_vectors)
endif()
