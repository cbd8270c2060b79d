# Compile flags for a fuzzing build: every target gets libFuzzer's coverage instrumentation and
# ASan + UBSan with every finding fatal; fuzz executables add -fsanitize=fuzzer when linking.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  # vptr: needs RTTI, and the onboard libraries build with -fno-rtti.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=vptr
                      -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
