# drivers/gpio/: the TriggerInput/StatusOutput interfaces (levelscan::gpio), their fakes
# (levelscan::gpio_fake) and the libgpiod backend (levelscan::gpiod, only when libgpiod is found).

add_library(levelscan_gpio src/gpio.cpp)
add_library(levelscan::gpio ALIAS levelscan_gpio)
set_target_properties(levelscan_gpio PROPERTIES EXPORT_NAME gpio OUTPUT_NAME levelscan_gpio)
target_include_directories(levelscan_gpio PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(levelscan_gpio PUBLIC levelscan::bus levelscan::core)
levelscan_warnings(levelscan_gpio)
levelscan_no_exceptions(levelscan_gpio)

add_library(levelscan_gpio_fake src/fake_gpio.cpp)
add_library(levelscan::gpio_fake ALIAS levelscan_gpio_fake)
set_target_properties(levelscan_gpio_fake PROPERTIES EXPORT_NAME gpio_fake
  OUTPUT_NAME levelscan_gpio_fake)
target_link_libraries(levelscan_gpio_fake PUBLIC levelscan::gpio)
levelscan_warnings(levelscan_gpio_fake)
# No exceptions, but RTTI kept so RTTI-built tests and host tools can use the fakes.
target_compile_options(levelscan_gpio_fake PRIVATE -fno-exceptions)

set(levelscan_gpio_targets levelscan_gpio levelscan_gpio_fake)

find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(GPIOD QUIET IMPORTED_TARGET libgpiod)
endif()
if(GPIOD_FOUND)
  if(GPIOD_VERSION VERSION_GREATER_EQUAL 2)
    set(levelscan_gpiod_api 2)
  else()
    set(levelscan_gpiod_api 1)
  endif()
  add_library(levelscan_gpiod src/gpiod_common.cpp src/gpiod_v${levelscan_gpiod_api}.cpp)
  add_library(levelscan::gpiod ALIAS levelscan_gpiod)
  set_target_properties(levelscan_gpiod PROPERTIES EXPORT_NAME gpiod OUTPUT_NAME levelscan_gpiod)
  target_link_libraries(levelscan_gpiod PUBLIC levelscan::gpio)

  # A static executable (levelscan-fw with LEVELSCAN_FW_STATIC, or everything with -static in
  # CMAKE_EXE_LINKER_FLAGS, as the VM rig builds) must link libgpiod.a: pkg-config's imported
  # target points at the shared library.
  set(levelscan_gpiod_static_default OFF)
  if(CMAKE_EXE_LINKER_FLAGS MATCHES "(^| )-static( |$)")
    set(levelscan_gpiod_static_default ON)
  endif()
  option(LEVELSCAN_GPIOD_STATIC "Link libgpiod statically (libgpiod.a)" ${levelscan_gpiod_static_default})
  if(LEVELSCAN_GPIOD_STATIC OR LEVELSCAN_FW_STATIC)
    find_library(LEVELSCAN_GPIOD_ARCHIVE NAMES libgpiod.a
      HINTS ${GPIOD_STATIC_LIBRARY_DIRS} ${GPIOD_LIBRARY_DIRS} NO_CMAKE_SYSTEM_PATH)
    if(NOT LEVELSCAN_GPIOD_ARCHIVE)
      find_library(LEVELSCAN_GPIOD_ARCHIVE NAMES libgpiod.a)
    endif()
    if(NOT LEVELSCAN_GPIOD_ARCHIVE)
      message(FATAL_ERROR "a static libgpiod (LEVELSCAN_GPIOD_STATIC or LEVELSCAN_FW_STATIC) was "
        "asked for but libgpiod.a was not found (-DLEVELSCAN_FW_STATIC=OFF links it dynamically)")
    endif()
    target_include_directories(levelscan_gpiod SYSTEM PRIVATE ${GPIOD_INCLUDE_DIRS})
    target_link_libraries(levelscan_gpiod PUBLIC
      $<BUILD_INTERFACE:${LEVELSCAN_GPIOD_ARCHIVE}> $<INSTALL_INTERFACE:gpiod>)
  else()
    target_link_libraries(levelscan_gpiod PUBLIC
      $<BUILD_INTERFACE:PkgConfig::GPIOD> $<INSTALL_INTERFACE:gpiod>)
  endif()
  levelscan_warnings(levelscan_gpiod)
  levelscan_no_exceptions(levelscan_gpiod)
  list(APPEND levelscan_gpio_targets levelscan_gpiod)
  message(STATUS "levelscan: libgpiod ${GPIOD_VERSION} (API v${levelscan_gpiod_api}), "
                 "static=${LEVELSCAN_GPIOD_STATIC}: building levelscan::gpiod")
else()
  message(STATUS "levelscan: libgpiod not found (pkg-config libgpiod): levelscan::gpiod not built")
endif()

install(TARGETS ${levelscan_gpio_targets} EXPORT levelscanTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/levelscan DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
