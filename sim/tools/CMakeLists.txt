# sim/tools: the offline `levelscan` command (scan, record; decompose and bench register the same
# way). Its pieces are a static library so tests/cli can test them directly.
find_package(CLI11 CONFIG QUIET)
find_package(nlohmann_json 3 QUIET)
find_package(PNG QUIET)
if(NOT (CLI11_FOUND AND nlohmann_json_FOUND AND PNG_FOUND AND TARGET levelscan::pointio
        AND TARGET levelscan::candump AND TARGET levelscan::protocol))
  message(STATUS "levelscan command not built: needs CLI11, nlohmann_json, libpng, pointio, candump, protocol")
  return()
endif()

add_library(levelscan_cli STATIC
  bench_command.cpp
  bus_timing.cpp
  canvas.cpp
  cloud_input.cpp
  decompose_command.cpp
  plane_json.cpp
  plane_table.cpp
  png_image.cpp
  progress.cpp
  record_command.cpp
  scan_command.cpp
  scan_images.cpp
  scan_recording.cpp
)
add_library(levelscan::cli ALIAS levelscan_cli)
if(NOT TARGET levelscan::decompose_mt)  # the decomposition's thread driver
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../decompose_mt ${CMAKE_CURRENT_BINARY_DIR}/decompose_mt)
endif()
target_include_directories(levelscan_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(levelscan_cli PUBLIC levelscan::core levelscan::pointio levelscan::candump
  levelscan::protocol levelscan::decompose_mt CLI11::CLI11 nlohmann_json::nlohmann_json PNG::PNG)
levelscan_warnings(levelscan_cli)

add_executable(levelscan main.cpp)
target_link_libraries(levelscan PRIVATE levelscan_cli)
levelscan_warnings(levelscan)
install(TARGETS levelscan EXPORT levelscanTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
