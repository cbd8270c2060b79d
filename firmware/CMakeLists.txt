# firmware/: levelscan-fw, the onboard program, and levelscan_firmware, the application it runs
# (assembler, forward view, result encoding, heartbeat, trigger and status logic).
add_library(levelscan_firmware
  src/app.cpp
  src/frame_queue.cpp
  src/cli_options.cpp
  src/system_clock.cpp
  src/throughput.cpp
)
add_library(levelscan::firmware ALIAS levelscan_firmware)
set_target_properties(levelscan_firmware PROPERTIES EXPORT_NAME firmware
  OUTPUT_NAME levelscan_firmware)
target_include_directories(levelscan_firmware PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_firmware PUBLIC levelscan::core levelscan::protocol levelscan::can
  levelscan::gpio)
levelscan_warnings(levelscan_firmware)
# No exceptions; RTTI kept so RTTI-built tests can derive from TxObserver.
target_compile_options(levelscan_firmware PRIVATE -fno-exceptions)
set(levelscan_firmware_targets levelscan_firmware)

# The program: SocketCAN and libgpiod when built, candump replay/emit when sim/ is built.
if(TARGET levelscan::socketcan)
  add_executable(levelscan-fw src/main.cpp src/result_printer.cpp)
  target_link_libraries(levelscan-fw PRIVATE levelscan::firmware levelscan::socketcan)
  if(TARGET levelscan::gpiod)
    target_link_libraries(levelscan-fw PRIVATE levelscan::gpiod)
    target_compile_definitions(levelscan-fw PRIVATE LEVELSCAN_FW_HAVE_GPIOD=1)
  endif()
  if(TARGET levelscan::replay)
    target_link_libraries(levelscan-fw PRIVATE levelscan::replay levelscan::candump)
    target_compile_definitions(levelscan-fw PRIVATE LEVELSCAN_FW_HAVE_REPLAY=1)
  endif()
  if(LEVELSCAN_FW_STATIC)
    target_link_options(levelscan-fw PRIVATE -static)
  endif()
  levelscan_warnings(levelscan-fw)
  levelscan_no_exceptions(levelscan-fw)
  list(APPEND levelscan_firmware_targets levelscan-fw)
else()
  message(STATUS "levelscan: no SocketCAN backend: levelscan-fw not built")
endif()

install(TARGETS ${levelscan_firmware_targets} EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
