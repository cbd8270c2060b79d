# drivers/can/: the CanBus interface (levelscan::can), its fixed-capacity fake
# (levelscan::can_fake) and the Linux SocketCAN backend (levelscan::socketcan).

add_library(levelscan_can src/can_bus.cpp src/can_error.cpp)
add_library(levelscan::can ALIAS levelscan_can)
set_target_properties(levelscan_can PROPERTIES EXPORT_NAME can OUTPUT_NAME levelscan_can)
target_include_directories(levelscan_can PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_can PUBLIC levelscan::bus levelscan::core)
levelscan_warnings(levelscan_can)
levelscan_no_exceptions(levelscan_can)

add_library(levelscan_can_fake src/fake_can_bus.cpp)
add_library(levelscan::can_fake ALIAS levelscan_can_fake)
set_target_properties(levelscan_can_fake PROPERTIES EXPORT_NAME can_fake OUTPUT_NAME levelscan_can_fake)
target_link_libraries(levelscan_can_fake PUBLIC levelscan::can)
levelscan_warnings(levelscan_can_fake)
# No exceptions, but RTTI kept: tests and host tools (built with RTTI) instantiate
# FixedFakeCanBus<...>, whose typeinfo needs FakeCanBus's, emitted here.
target_compile_options(levelscan_can_fake PRIVATE -fno-exceptions)

set(levelscan_can_targets levelscan_can levelscan_can_fake)
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  add_library(levelscan_socketcan src/socketcan.cpp src/socketcan_codec.cpp)
  add_library(levelscan::socketcan ALIAS levelscan_socketcan)
  set_target_properties(levelscan_socketcan PROPERTIES EXPORT_NAME socketcan
    OUTPUT_NAME levelscan_socketcan)
  target_link_libraries(levelscan_socketcan PUBLIC levelscan::can)
  levelscan_warnings(levelscan_socketcan)
  levelscan_no_exceptions(levelscan_socketcan)
  list(APPEND levelscan_can_targets levelscan_socketcan)
else()
  message(STATUS "levelscan: not Linux, SocketCAN backend not built")
endif()

install(TARGETS ${levelscan_can_targets} EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
