# drivers/: the bus contract (protocol/) and the Linux backends (can/, gpio/), each its own target.
foreach(module bus protocol can gpio)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
