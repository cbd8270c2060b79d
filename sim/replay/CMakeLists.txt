# sim/replay: candump logs (or frames in memory) replayed onto the CanBus interface, as fast as
# possible or with the recorded timing, and a seeded fault injector (issue 8).
add_library(levelscan_replay src/replay.cpp src/fault_injector.cpp)
add_library(levelscan::replay ALIAS levelscan_replay)
set_target_properties(levelscan_replay PROPERTIES EXPORT_NAME replay OUTPUT_NAME levelscan_replay)
target_include_directories(levelscan_replay PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_replay PUBLIC levelscan::can levelscan::candump levelscan::protocol)
levelscan_warnings(levelscan_replay)
# No exceptions: levelscan-fw links it for --replay and --faults. RTTI kept (tests use it).
target_compile_options(levelscan_replay PRIVATE -fno-exceptions)
install(TARGETS levelscan_replay EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
