# tests/support/: what several test folders share.

# levelscan::alloc_counter replaces the global allocation functions of the test binary that links
# it with counting ones (alloc_counter.hpp) and adds the tests that the counting works there.
# A static executable (-static, as the qemu VM rig links its guest tests) cannot replace malloc
# next to libc.a's, so there only operator new is counted.
set(levelscan_alloc_counter_counts_malloc 1)
if(CMAKE_EXE_LINKER_FLAGS MATCHES "(^| )-static( |$)")
  set(levelscan_alloc_counter_counts_malloc 0)
endif()
add_library(levelscan_alloc_counter OBJECT alloc_counter.cpp alloc_counter_test.cpp)
add_library(levelscan::alloc_counter ALIAS levelscan_alloc_counter)
target_include_directories(levelscan_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(levelscan_alloc_counter PRIVATE
  LEVELSCAN_ALLOC_COUNTER_COUNTS_MALLOC=${levelscan_alloc_counter_counts_malloc})
target_link_libraries(levelscan_alloc_counter PUBLIC GTest::gtest)
levelscan_warnings(levelscan_alloc_counter)
