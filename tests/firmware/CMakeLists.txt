# tests/firmware: the firmware loop on fakes (App), its flags, the no-allocation proof, and
# levelscan-fw itself on a replayed log whose emitted frames cantools checks against the DBC.
add_library(levelscan_fw_test_support STATIC support/scan_frames.cpp)
target_include_directories(levelscan_fw_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(levelscan_fw_test_support PUBLIC levelscan::firmware levelscan::protocol
  levelscan::can_fake levelscan::gpio_fake levelscan::scene)
levelscan_warnings(levelscan_fw_test_support)

add_executable(test_firmware app_test.cpp cli_test.cpp memory_test.cpp)
target_link_libraries(test_firmware PRIVATE levelscan_fw_test_support GTest::gtest_main)
levelscan_warnings(test_firmware)
gtest_discover_tests(test_firmware TEST_PREFIX "firmware." DISCOVERY_TIMEOUT 60)

add_executable(test_firmware_no_alloc no_alloc_test.cpp)
target_link_libraries(test_firmware_no_alloc PRIVATE levelscan_fw_test_support
  levelscan::alloc_counter GTest::gtest_main)
levelscan_warnings(test_firmware_no_alloc)
gtest_discover_tests(test_firmware_no_alloc TEST_PREFIX "firmware." DISCOVERY_TIMEOUT 60)

if(TARGET levelscan-fw AND TARGET levelscan::candump)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(Python3 COMPONENTS Interpreter REQUIRED)
  add_executable(firmware_make_replay_vectors make_replay_vectors.cpp)
  target_link_libraries(firmware_make_replay_vectors PRIVATE levelscan_fw_test_support
    levelscan::candump nlohmann_json::nlohmann_json)
  levelscan_warnings(firmware_make_replay_vectors)

  set(fw_dir ${CMAKE_CURRENT_BINARY_DIR}/replay)
  file(MAKE_DIRECTORY ${fw_dir})
  add_test(NAME firmware.cli.make_replay_vectors
    COMMAND firmware_make_replay_vectors ${fw_dir}/scan.log ${fw_dir}/expect.json)
  set_tests_properties(firmware.cli.make_replay_vectors PROPERTIES FIXTURES_SETUP fw_vectors)

  # The README's main job on a generated log: per-scan wall/door lines and a counters line.
  add_test(NAME firmware.cli.replay_emit
    COMMAND levelscan-fw --replay ${fw_dir}/scan.log --emit ${fw_dir}/out.log --deterministic
      --heartbeat-ms 0)
  set_tests_properties(firmware.cli.replay_emit PROPERTIES
    FIXTURES_REQUIRED fw_vectors FIXTURES_SETUP fw_emitted
    PASS_REGULAR_EXPRESSION "scan 1: wall [0-9.]+ m2.*door leaf.*scan 2: wall.*door opening.*scan 3: dropped \\(crc_mismatch\\).*scan 4: wall [0-9.]+ m2.*no door.*counters: frames_in=[0-9]+ scans_completed=3 scans_dropped=1 crc_mismatch=1 published=3")

  # What it sent, decoded with cantools and compared signal by signal with the direct analysis.
  add_test(NAME firmware.cli.emitted_frames_agree_with_dbc
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/protocol/check_dbc.py
      --dbc ${PROJECT_SOURCE_DIR}/drivers/protocol/levelscan.dbc
      --log ${fw_dir}/out.log --expect ${fw_dir}/expect.json)
  set_tests_properties(firmware.cli.emitted_frames_agree_with_dbc PROPERTIES
    FIXTURES_REQUIRED fw_emitted)

  # The same replay under faults: finishes, reports what the injector did.
  add_test(NAME firmware.cli.replay_with_faults
    COMMAND levelscan-fw --replay ${fw_dir}/scan.log --faults
      drop=0.01,dup=0.01,reorder=0.01,corrupt=0.01,error=0.001,busoff=0.0005,cut=0.05
      --fault-seed 7 --quiet)
  set_tests_properties(firmware.cli.replay_with_faults PROPERTIES FIXTURES_REQUIRED fw_vectors
    PASS_REGULAR_EXPRESSION "faults: seed=7 .*counters: ")

  # Failures: a clear one-line message and a non-zero exit.
  file(WRITE ${fw_dir}/bad.log "(1.000000) can0 300#0000000000000100\n(1.000100) can0 30G#00\n")
  add_test(NAME firmware.cli.malformed_log_names_the_line
    COMMAND levelscan-fw --replay ${fw_dir}/bad.log)
  set_tests_properties(firmware.cli.malformed_log_names_the_line PROPERTIES
    WILL_FAIL TRUE)
  add_test(NAME firmware.cli.malformed_log_message
    COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:levelscan-fw> -DARGS=--replay|${fw_dir}/bad.log
      -DEXPECT_RC=1 -DEXPECT_ERR=bad.log:\ line\ 2 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  add_test(NAME firmware.cli.missing_log
    COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:levelscan-fw> -DARGS=--replay|${fw_dir}/none.log
      -DEXPECT_RC=1 -DEXPECT_ERR=none.log:\ cannot\ open -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  add_test(NAME firmware.cli.can_interface_unavailable
    COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:levelscan-fw> -DARGS=--can|nosuchcan7
      -DEXPECT_RC=1 -DEXPECT_ERR=cannot\ open\ CAN\ interface\ nosuchcan7
      -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  add_test(NAME firmware.cli.bad_flag
    COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:levelscan-fw> -DARGS=--replay|x.log|--node|99
      -DEXPECT_RC=2 -DEXPECT_ERR=--node -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  add_test(NAME firmware.cli.bad_fault_spec
    COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:levelscan-fw>
      -DARGS=--replay|${fw_dir}/scan.log|--faults|drop=2 -DEXPECT_RC=2 -DEXPECT_ERR=outside
      -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_exit.cmake)
  set_tests_properties(firmware.cli.bad_fault_spec PROPERTIES FIXTURES_REQUIRED fw_vectors)
  # Issue 7: the whole firmware within 16 MB (decimal) for the default 262,144-point capacity, on
  # the bundled scans. Only for the static build: a dynamic one's resident memory holds whatever
  # the host's shared libraries fault in.
  if(LEVELSCAN_FW_STATIC)
    foreach(scan office_door_flush office_door_flush.fd blank_wall)
      add_test(NAME firmware.cli.peak_memory_within_16MB.${scan}
        COMMAND ${CMAKE_COMMAND} -DCMD=$<TARGET_FILE:levelscan-fw>
          -DARGS=--replay|${PROJECT_SOURCE_DIR}/sim/data/${scan}.log|--quiet
          -DLIMIT_BYTES=16000000 -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_peak_memory.cmake)
    endforeach()
  endif()
  add_test(NAME firmware.cli.help COMMAND levelscan-fw --help)
  set_tests_properties(firmware.cli.help PROPERTIES PASS_REGULAR_EXPRESSION "usage: levelscan-fw")
endif()
