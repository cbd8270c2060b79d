# sim/candump: candump `-l` log lines parsed and formatted, a file reader and a writer.
add_library(levelscan_candump src/candump.cpp)
add_library(levelscan::candump ALIAS levelscan_candump)
set_target_properties(levelscan_candump PROPERTIES EXPORT_NAME candump OUTPUT_NAME levelscan_candump)
target_include_directories(levelscan_candump PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_candump PUBLIC levelscan::bus levelscan::core)
levelscan_warnings(levelscan_candump)
# No exceptions: the firmware's --replay/--emit may link it.
levelscan_no_exceptions(levelscan_candump)
install(TARGETS levelscan_candump EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
