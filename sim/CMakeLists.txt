# sim/: the host side. Point files, candump logs, scene generator, replay, and the levelscan command.
foreach(module pointio candump scene replay decompose_mt tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
