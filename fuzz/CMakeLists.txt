# fuzz/: libFuzzer targets for every parser and decoder, and the core fed arbitrary points and
# parameters (docs/robustness.md). Needs clang (-fsanitize=fuzzer).
#
# From the top-level CMakeLists (option LEVELSCAN_FUZZ, what scripts/configure-sanitized.sh sets
# for scripts/sanitize.sh and scripts/fuzz.sh): the top level includes fuzz/FuzzFlags.cmake before
# its first add_subdirectory, and add_subdirectory(fuzz) at the end; one tree then holds the
# sanitized tests and the fuzz targets:
#   cmake -S . -B build-asan -G Ninja -DCMAKE_CXX_COMPILER=clang++ -DLEVELSCAN_FUZZ=ON
# Standalone (the fuzz targets only): this file is the top of its own project and pulls in the
# repository with add_subdirectory(..), every target built with ASan + UBSan + fuzzer coverage:
#   cmake -S fuzz -B build-fuzz -G Ninja -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.16)
  project(levelscan_fuzz LANGUAGES C CXX)
  set(CMAKE_CXX_STANDARD 17)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  set(LEVELSCAN_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  set(LEVELSCAN_BUILD_BENCH OFF CACHE BOOL "" FORCE)
  # clang warns where gcc does not (-Wdouble-promotion in core/src); the fuzz build is about
  # runtime findings, so warnings stay warnings here (the gcc build keeps -Werror).
  set(LEVELSCAN_WERROR OFF CACHE BOOL "" FORCE)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
  endif()
  include(${CMAKE_CURRENT_SOURCE_DIR}/FuzzFlags.cmake)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. levelscan)
endif()

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(STATUS "fuzz: libFuzzer needs clang (CMAKE_CXX_COMPILER=clang++); fuzz targets skipped")
  return()
endif()

set(levelscan_fuzz_targets)
function(levelscan_fuzz_target name)
  add_executable(fuzz_${name} targets/${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  levelscan_warnings(fuzz_${name})
  set(levelscan_fuzz_targets ${levelscan_fuzz_targets} fuzz_${name} PARENT_SCOPE)
endfunction()

levelscan_fuzz_target(pointio_pcd levelscan::pointio)
levelscan_fuzz_target(pointio_ply levelscan::pointio)
levelscan_fuzz_target(pointio_text levelscan::pointio)
levelscan_fuzz_target(candump_line levelscan::candump)
levelscan_fuzz_target(protocol_decode levelscan::protocol)
levelscan_fuzz_target(scan_assembler levelscan::protocol)
levelscan_fuzz_target(can_kernel levelscan::socketcan)
levelscan_fuzz_target(core_scan levelscan::core)
levelscan_fuzz_target(core_forward levelscan::core)
levelscan_fuzz_target(core_decompose levelscan::core)
add_custom_target(fuzz_all DEPENDS ${levelscan_fuzz_targets})
