# drivers/protocol: the levelscan bus contract. Pure codec, CRC-32 and the scan assembler; the
# published DBC (levelscan.dbc) describes the default config (base id 0x300, node 0).
add_library(levelscan_protocol
  src/codec.cpp
  src/crc32.cpp
  src/scan_assembler.cpp
)
add_library(levelscan::protocol ALIAS levelscan_protocol)
set_target_properties(levelscan_protocol PROPERTIES EXPORT_NAME protocol OUTPUT_NAME levelscan_protocol)
target_include_directories(levelscan_protocol PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_protocol PUBLIC levelscan::core levelscan::bus)
levelscan_warnings(levelscan_protocol)
levelscan_no_exceptions(levelscan_protocol)
install(TARGETS levelscan_protocol EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES levelscan.dbc DESTINATION ${CMAKE_INSTALL_DATADIR}/levelscan)
