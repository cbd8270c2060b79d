find_package(GTest REQUIRED)
include(GoogleTest)

# Each folder under tests/ is one module's suite and owns its CMakeLists.txt.
file(GLOB levelscan_test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT levelscan_test_dirs)
foreach(dir ${levelscan_test_dirs})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
