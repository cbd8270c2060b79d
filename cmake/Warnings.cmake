# The project's own targets build warning-clean with libcanard's warning set.
function(levelscan_warnings target)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(${target} PRIVATE
      -Wall -Wextra -pedantic -Wconversion -Wsign-conversion -Wdouble-promotion
      -Wshadow -Wcast-align -Wnon-virtual-dtor -Wold-style-cast -Wnull-dereference)
    if(LEVELSCAN_WERROR)
      target_compile_options(${target} PRIVATE -Werror)
    endif()
  endif()
endfunction()

# Firmware-style code: no exceptions, no RTTI.
function(levelscan_no_exceptions target)
  target_compile_options(${target} PRIVATE -fno-exceptions -fno-rtti)
endfunction()
