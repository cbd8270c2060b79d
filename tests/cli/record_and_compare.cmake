# cmake -DEXE=levelscan -DPOINTS=scan.pcd -DWANT=shipped.log -DOUT=new.log [-DARGS=--fd] -P this
# Records POINTS again and fails unless the new log equals the shipped one byte for byte.
separate_arguments(args UNIX_COMMAND "${ARGS}")
execute_process(COMMAND ${EXE} record ${POINTS} --out ${OUT} ${args} --quiet
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "levelscan record failed (${rc}): ${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT} ${WANT} RESULT_VARIABLE diff)
if(NOT diff EQUAL 0)
  message(FATAL_ERROR "${WANT} is not what `levelscan record ${POINTS} ${ARGS}` writes now "
    "(${OUT}); regenerate it with the command in sim/data/README.md")
endif()
message(STATUS "${WANT}: reproduced byte for byte")
