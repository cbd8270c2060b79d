# bench/: Google Benchmark suite (issue 7). Each binary prints Google Benchmark's table and then a
# summary with the median and worst iteration, points per second and the ratio to a plain pass.
# Smoke tests (label bench) run each binary once, briefly, with no timing assertion.

if(NOT TARGET levelscan::scene OR NOT TARGET levelscan::pointio)
  message(STATUS "benchmarks need sim/scene and sim/pointio (LEVELSCAN_BUILD_HOST_TOOLS): not built")
  return()
endif()

add_library(levelscan_bench_support STATIC
  support/bench_report.cpp
  support/room_scan.cpp
)
target_include_directories(levelscan_bench_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(levelscan_bench_support PUBLIC levelscan::core levelscan::scene
  benchmark::benchmark)
levelscan_warnings(levelscan_bench_support)

set(levelscan_bench_binaries)
function(levelscan_bench name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE levelscan_bench_support)
  levelscan_warnings(${name})
  set(levelscan_bench_binaries ${levelscan_bench_binaries} ${name} PARENT_SCOPE)
endfunction()

levelscan_bench(bench_scan bench_scan.cpp)
levelscan_bench(bench_forward bench_forward.cpp)
target_link_libraries(bench_forward PRIVATE levelscan::pointio)
target_compile_definitions(bench_forward PRIVATE
  LEVELSCAN_SIM_DATA_DIR="${PROJECT_SOURCE_DIR}/sim/data")
levelscan_bench(bench_pointio bench_pointio.cpp)
target_link_libraries(bench_pointio PRIVATE levelscan::pointio)

# The paper-like cloud comes from the decomposition tests' header (one definition of that cloud).
if(TARGET levelscan::decompose_mt AND EXISTS ${PROJECT_SOURCE_DIR}/tests/decompose/paper_cloud.hpp)
  levelscan_bench(bench_decompose bench_decompose.cpp)
  target_include_directories(bench_decompose PRIVATE ${PROJECT_SOURCE_DIR}/tests/decompose)
  target_link_libraries(bench_decompose PRIVATE levelscan::decompose_mt)

  # Not a benchmark: the same jobs in a plain loop, for callgrind and perf.
  add_executable(profile_job profile_job.cpp)
  target_include_directories(profile_job PRIVATE ${PROJECT_SOURCE_DIR}/tests/decompose)
  target_link_libraries(profile_job PRIVATE levelscan_bench_support)
  levelscan_warnings(profile_job)
endif()

if(TARGET levelscan::firmware)
  levelscan_bench(bench_firmware bench_firmware.cpp)
  target_link_libraries(bench_firmware PRIVATE levelscan::firmware levelscan::protocol)
endif()

# Smoke: every binary once with a tiny minimum time and one repetition; the scaling sets are
# cut to the small sizes so a loaded CI machine gets through.
foreach(b IN LISTS levelscan_bench_binaries)
  add_test(NAME bench.smoke.${b}
    COMMAND ${b} --benchmark_min_time=0.01 --benchmark_repetitions=1
            "--benchmark_filter=-points:(500000|1000000|2000000)$")
  set_tests_properties(bench.smoke.${b} PROPERTIES LABELS bench TIMEOUT 600)
endforeach()
