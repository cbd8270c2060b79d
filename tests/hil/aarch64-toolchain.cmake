# Cross toolchain for aarch64 (Debian's gcc-aarch64-linux-gnu / g++-aarch64-linux-gnu).
#   cmake -DCMAKE_TOOLCHAIN_FILE=tests/hil/aarch64-toolchain.cmake \
#         -DLEVELSCAN_AARCH64_SYSROOT=<prefix tree with arm64 googletest and libgpiod> ...
# tests/hil/run-vm.sh builds that tree (googletest from /usr/src/googletest, libgpiod from
# Debian's arm64 .debs). Tests run under qemu-aarch64-static through CMAKE_CROSSCOMPILING_EMULATOR.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(CMAKE_LIBRARY_ARCHITECTURE aarch64-linux-gnu)

set(LEVELSCAN_AARCH64_SYSROOT "" CACHE PATH
  "Prefix tree (usr/include, usr/lib/aarch64-linux-gnu) with aarch64 googletest and libgpiod")
# try_compile projects re-read this file; pass the variable on to them.
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES LEVELSCAN_AARCH64_SYSROOT)

set(CMAKE_FIND_ROOT_PATH /usr/aarch64-linux-gnu)
if(LEVELSCAN_AARCH64_SYSROOT)
  list(PREPEND CMAKE_FIND_ROOT_PATH ${LEVELSCAN_AARCH64_SYSROOT})
  # pkg-config (e.g. libgpiod.pc) answers with the aarch64 tree, never the host's.
  set(ENV{PKG_CONFIG_SYSROOT_DIR} ${LEVELSCAN_AARCH64_SYSROOT})
  set(ENV{PKG_CONFIG_LIBDIR}
    "${LEVELSCAN_AARCH64_SYSROOT}/usr/lib/aarch64-linux-gnu/pkgconfig:${LEVELSCAN_AARCH64_SYSROOT}/usr/share/pkgconfig")
endif()
# Host programs, target libraries. Headers and CMake packages may come from the host too:
# Eigen is header-only and arch-independent (/usr/include/eigen3, /usr/share/eigen3/cmake).
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)

find_program(LEVELSCAN_QEMU_AARCH64 NAMES qemu-aarch64-static qemu-aarch64)
if(LEVELSCAN_QEMU_AARCH64)
  # -L: the aarch64 libc and loader; -E: shared libraries of the extra prefix (libgpiod).
  set(CMAKE_CROSSCOMPILING_EMULATOR ${LEVELSCAN_QEMU_AARCH64} -L /usr/aarch64-linux-gnu)
  if(LEVELSCAN_AARCH64_SYSROOT)
    list(APPEND CMAKE_CROSSCOMPILING_EMULATOR
      -E LD_LIBRARY_PATH=${LEVELSCAN_AARCH64_SYSROOT}/usr/lib/aarch64-linux-gnu)
  endif()
endif()
