# Hardware in the loop: Debian's real kernel under qemu with vcan and gpio-sim (amd64 and arm64
# guests), and the aarch64 unit tests under qemu-aarch64-static. See README.md beside this file.
# The tests fetch Debian packages into ${LEVELSCAN_HIL_CACHE:-~/.cache/levelscan-hil}; they exit 77
# (skipped) where qemu, the cross compiler or the Debian archive cannot be used.
option(LEVELSCAN_HIL "Register the qemu hardware-in-the-loop tests (label hil)" ON)
if(NOT LEVELSCAN_HIL)
  return()
endif()

set(hil_script ${CMAKE_CURRENT_SOURCE_DIR}/run-vm.sh)
set(hil_tests hil_vm_amd64 hil_vm_arm64 hil_qemu_user_arm64)
add_test(NAME hil_vm_amd64 COMMAND ${hil_script} amd64)
add_test(NAME hil_vm_arm64 COMMAND ${hil_script} arm64)
add_test(NAME hil_qemu_user_arm64 COMMAND ${hil_script} arm64-user)
# The three share the download cache, the arm64 sysroot and the host-tools build: one at a time.
set_tests_properties(${hil_tests} PROPERTIES
  LABELS hil
  TIMEOUT 1800
  SKIP_RETURN_CODE 77
  RESOURCE_LOCK levelscan_hil_cache
  # The loop stage's host tools (levelscan, levelscan-fw) come from this build when it has them.
  ENVIRONMENT LEVELSCAN_HIL_HOST_BUILD=${CMAKE_BINARY_DIR})
# Generous: from an empty cache a VM test builds the guest's binaries and the host tools and
# replays a 200k-point scan under TCG (about 10 min on 2 cores shared with other builds); the
# user-mode test builds everything for aarch64 and runs every unit test under emulation.

foreach(tool qemu-system-x86_64 qemu-system-aarch64 qemu-aarch64-static aarch64-linux-gnu-g++)
  string(MAKE_C_IDENTIFIER "LEVELSCAN_HIL_${tool}" var)
  find_program(${var} ${tool})
  if(NOT ${var})
    message(STATUS "hil: ${tool} not found: the hil tests that need it will be skipped "
                   "(run tests/hil/install-deps.sh)")
  endif()
endforeach()
