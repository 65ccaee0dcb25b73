# Magnetometer calibration: host tests (CMocka) with a double-precision session generator, the
# qahrs-magcal CLI test, and the on-target (simavr) test of the AVR build.
if(QAHRS_AVR)
  add_executable(magcal_fw magcal_fw.c)
  target_include_directories(magcal_fw PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
  target_link_libraries(magcal_fw PRIVATE qahrs qahrs_warnings)
  target_link_options(magcal_fw PRIVATE "-Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/magcal_fw.map")
  set_target_properties(magcal_fw PROPERTIES SUFFIX ".elf")
  # EEPROM store of the example firmware (port/avr/magcal_store.c), on target
  add_executable(magcal_store_fw magcal_store_fw.c "${PROJECT_SOURCE_DIR}/port/avr/magcal_store.c")
  target_include_directories(magcal_store_fw PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness"
                             "${PROJECT_SOURCE_DIR}/port/avr")
  target_link_libraries(magcal_store_fw PRIVATE qahrs qahrs_warnings)
  set_target_properties(magcal_store_fw PROPERTIES SUFFIX ".elf")
else()
  add_library(qahrs_magcal_session STATIC magcal_session.c)
  target_include_directories(qahrs_magcal_session PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(qahrs_magcal_session PUBLIC m PRIVATE qahrs_warnings)
  qahrs_add_host_test(test_magcal SOURCES test_magcal.c
                      LIBS qahrs qahrs_magcal_session PkgConfig::CMOCKA m TIMEOUT 300)
  if(TARGET qahrs_sim)
    target_link_libraries(test_magcal PRIVATE qahrs_sim)
    target_compile_definitions(test_magcal PRIVATE MAGCAL_HAVE_SIM=1)
  else()
    target_compile_definitions(test_magcal PRIVATE MAGCAL_HAVE_SIM=0)
  endif()
  if(TARGET qahrs-magcal)
    add_executable(magcal_gen_csv magcal_gen_csv.c)
    target_link_libraries(magcal_gen_csv PRIVATE qahrs_magcal_session qahrs_warnings)
    add_test(NAME test_magcal_cli
             COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/test_magcal_cli.sh"
                     $<TARGET_FILE:magcal_gen_csv> $<TARGET_FILE:qahrs-magcal>
                     "${CMAKE_CURRENT_BINARY_DIR}/cli")
    set_tests_properties(test_magcal_cli PROPERTIES TIMEOUT 60 LABELS "host")
  endif()
  if(TARGET qahrs_avrsim AND QAHRS_BUILD_AVR)
    set(_fw "${QAHRS_AVR_BINARY_DIR}/tests/magcal")
    qahrs_add_host_test(test_magcal_avr SOURCES test_magcal_avr.c
                        LIBS qahrs_avrsim qahrs qahrs_magcal_session PkgConfig::CMOCKA m
                        ARGS "${_fw}/magcal_fw.elf" "${_fw}/magcal_fw.map" "${_fw}/magcal_store_fw.elf"
                        LABELS avr TIMEOUT 300)
    # libsimavr 1.6 leaks its IRQ tables (nothing in its API frees them): LeakSanitizer off here.
    set_property(TEST test_magcal_avr APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
  # The calibration firmware (port/avr/examples/calibrate) against the virtual LSM9DS1.
  if(TARGET qahrs_vlsm9ds1 AND QAHRS_BUILD_AVR)
    set(_fw "${QAHRS_AVR_BINARY_DIR}/port/avr/examples/calibrate")
    qahrs_add_host_test(test_magcal_firmware SOURCES test_magcal_firmware.c
                        LIBS qahrs_vlsm9ds1 qahrs_magcal_session PkgConfig::CMOCKA m
                        ARGS "${_fw}/calibrate.elf" "${_fw}/calibrate_corrupt.elf"
                        LABELS "avr;firmware" TIMEOUT 300)
    # libsimavr leaks (see above): LeakSanitizer off for this simavr runner too.
    set_property(TEST test_magcal_firmware APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
endif()
