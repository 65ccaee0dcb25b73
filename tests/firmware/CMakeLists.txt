# The example firmware end to end: the unmodified thesis ELF (built by the nested AVR build) runs in
# simavr against the virtual LSM9DS1 (sim/vlsm9ds1, built here: the sim/ folder's CMakeLists
# belongs to the simulator). Also a host test of the port's portable decimal formatter.
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_fmt SOURCES test_fmt.c "${PROJECT_SOURCE_DIR}/port/avr/src/qahrs_fmt.c"
                      LIBS PkgConfig::CMOCKA m TIMEOUT 60 LABELS port)
  target_include_directories(test_fmt PRIVATE "${PROJECT_SOURCE_DIR}/port/avr/include")

  find_package(PkgConfig REQUIRED)
  pkg_check_modules(VLSM_SIMAVR IMPORTED_TARGET simavr)
  pkg_check_modules(VLSM_LIBELF IMPORTED_TARGET libelf)
  if(VLSM_SIMAVR_FOUND AND VLSM_LIBELF_FOUND AND TARGET qahrs_sim)
    set(_v "${PROJECT_SOURCE_DIR}/sim/vlsm9ds1")
    add_library(qahrs_vlsm9ds1 STATIC "${_v}/vlsm9ds1.c")
    target_include_directories(qahrs_vlsm9ds1 PUBLIC "${_v}")
    target_link_libraries(qahrs_vlsm9ds1 PUBLIC qahrs_sim PkgConfig::VLSM_SIMAVR PkgConfig::VLSM_LIBELF m
                          PRIVATE qahrs_warnings)
    add_executable(vlsm9ds1 "${_v}/main.c")
    target_link_libraries(vlsm9ds1 PRIVATE qahrs_vlsm9ds1 qahrs_warnings)

    if(QAHRS_BUILD_AVR)
      set(_elf "${QAHRS_AVR_BINARY_DIR}/port/avr/examples/thesis/thesis.elf")
      qahrs_add_host_test(test_firmware_sim SOURCES test_firmware_sim.c
                          LIBS qahrs_vlsm9ds1 qahrs PkgConfig::CMOCKA m
                          ARGS "${_elf}" TIMEOUT 600 LABELS "avr;firmware")
      target_include_directories(test_firmware_sim PRIVATE
                                 "${PROJECT_SOURCE_DIR}/port/avr/examples/thesis")
      # libsimavr 1.6 leaks its IRQ tables (nothing in its API frees them): LeakSanitizer would
      # fail every simavr runner, so leak detection is off for this test only.
      set_property(TEST test_firmware_sim APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
    endif()
  else()
    message(WARNING "qahrs: simavr/libelf or qahrs_sim missing: no virtual LSM9DS1, no firmware tests")
  endif()
endif()
