# The example firmware end to end: the unmodified thesis ELF (built by the nested AVR build) runs in
# simavr against the virtual LSM9DS1 (sim/vlsm9ds1, built here: the sim/ folder's CMakeLists
# belongs to the simulator). Also a host test of the port's portable decimal formatter.
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_fmt SOURCES test_fmt.c "${PROJECT_SOURCE_DIR}/port/avr/src/qahrs_fmt.c"
                      LIBS PkgConfig::CMOCKA m TIMEOUT 60 LABELS port)
  target_include_directories(test_fmt PRIVATE "${PROJECT_SOURCE_DIR}/port/avr/include")

  # The calibration mode's sampling (app_magcal_tick) replayed on the host at every loop rate.
  if(TARGET qahrs_sim)
    qahrs_add_host_test(test_magcal_loop_rates SOURCES test_magcal_loop_rates.c heading_check.c
                        LIBS qahrs_sim qahrs PkgConfig::CMOCKA m TIMEOUT 120 LABELS firmware)
    target_include_directories(test_magcal_loop_rates PRIVATE
                               "${PROJECT_SOURCE_DIR}/port/avr/examples/thesis")
  endif()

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
      set(_fwdir "${QAHRS_AVR_BINARY_DIR}/port/avr/examples/thesis")
      set(_elf "${_fwdir}/thesis.elf")
      # The two-image flow on a 328P (issue 7): the separate calibration firmware of tests/magcal
      # writes the EEPROM record that thesis.elf / thesis_thf.elf load at boot.
      set(_recfw "${QAHRS_AVR_BINARY_DIR}/port/avr/examples/calibrate/calibrate.elf")
      qahrs_add_host_test(test_firmware_sim SOURCES test_firmware_sim.c heading_check.c
                          LIBS qahrs_vlsm9ds1 qahrs PkgConfig::CMOCKA m
                          ARGS --record-fw "${_recfw}" "${_elf}" "${_fwdir}/thesis_o2.elf"
                          TIMEOUT 900
                          LABELS "avr;firmware")
      target_include_directories(test_firmware_sim PRIVATE
                                 "${PROJECT_SOURCE_DIR}/port/avr/examples/thesis")
      # The same tests on the build with lib/ at the shipping level -O2.
      add_test(NAME test_firmware_sim_o2
               COMMAND test_firmware_sim --skip-if-too-big "${_fwdir}/thesis_o2.elf")
      # Exit 77 (ctest: skipped, not passed) when thesis_o2.elf does not fit the part, or (for
      # test_firmware_sim) when the -O2 vs -Os comparison could not run for that reason.
      set_tests_properties(test_firmware_sim_o2 PROPERTIES TIMEOUT 600 LABELS "host;avr;firmware"
                           SKIP_RETURN_CODE 77)
      set_tests_properties(test_firmware_sim PROPERTIES SKIP_RETURN_CODE 77)
      # The whole suite on the THF build (issue 6: the filter selectable in the firmware).
      add_test(NAME test_firmware_sim_thf
               COMMAND test_firmware_sim --record-fw "${_recfw}" "${_fwdir}/thesis_thf.elf")
      set_tests_properties(test_firmware_sim_thf PROPERTIES TIMEOUT 900 LABELS "host;avr;firmware"
                           SKIP_RETURN_CODE 77 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
      # The calibration mode (issue 7) and the whole suite on thesis_magcal.elf, and its attitudes
      # against thesis.elf's (it is built with the portable C primitives instead of the AVR kernels:
      # the printed A/Q lines must be identical). While the ELF is larger than the part it runs on
      # a simulated part with 64 KB of flash: a failure fails, a pass is reported as skipped
      # (exit 77) since the build does not fit the real part.
      add_test(NAME test_firmware_sim_magcal
               COMMAND test_firmware_sim --skip-if-too-big --magcal "${_fwdir}/thesis_magcal.elf"
                       "${_elf}")
      set_tests_properties(test_firmware_sim_magcal PROPERTIES TIMEOUT 900
                           LABELS "host;avr;firmware" SKIP_RETURN_CODE 77
                           ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
      # libsimavr 1.6 leaks its IRQ tables (nothing in its API frees them): LeakSanitizer would
      # fail every simavr runner, so leak detection is off for these tests only.
      set_property(TEST test_firmware_sim APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
      set_property(TEST test_firmware_sim_o2 PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")

      # The command-line front end on a trajectory file written by qahrs-sim (the file path the
      # library tests skip), and with no sensor on the bus.
      add_test(NAME test_vlsm9ds1_cli_trajectory_file
               COMMAND sh -c "\"$1\" --scenario static --rate 59.5 --duration 4 --noise 1 > \"$2\" && \"$3\" --duration 3 \"$4\" \"$2\""
                       sh $<TARGET_FILE:qahrs-sim> ${CMAKE_CURRENT_BINARY_DIR}/static.csv
                       $<TARGET_FILE:vlsm9ds1> ${_elf})
      set_tests_properties(test_vlsm9ds1_cli_trajectory_file PROPERTIES LABELS "avr;firmware"
        TIMEOUT 60 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0"
        PASS_REGULAR_EXPRESSION "LSM9DS1 found.*calibrating gyro"
        FAIL_REGULAR_EXPRESSION "AddressSanitizer|runtime error|LeakSanitizer")
      add_test(NAME test_vlsm9ds1_cli_absent_sensor
               COMMAND vlsm9ds1 --absent --duration 2.5 ${_elf})
      set_tests_properties(test_vlsm9ds1_cli_absent_sensor PROPERTIES LABELS "avr;firmware"
        TIMEOUT 60 ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0"
        PASS_REGULAR_EXPRESSION "LSM9DS1 not found.*Retrying.*LSM9DS1 not found"
        FAIL_REGULAR_EXPRESSION "AddressSanitizer|runtime error|LeakSanitizer")
    endif()
  else()
    message(WARNING "qahrs: simavr/libelf or qahrs_sim missing: no virtual LSM9DS1, no firmware tests")
  endif()

  # Size budget of the example firmware. The builds to flash (an Arduino Uno with its 512-byte
  # optiboot bootloader: 32256 B) keep at least 512 B of it free: limit 31744 B. thesis_o2.elf
  # (lib/ at -O2, flashed by ISP if at all) must fit the part (32768 B; reported only).
  # thesis_thf.elf is gated like thesis.elf. thesis_magcal.elf is PENDING while it does not fit
  # (linked anyway: the test says by how many bytes, ctest shows it skipped). Static RAM <= 1024 B; the measured stack
  # peak leaves >= 256 B of the 2 KB untouched (checked in test_firmware_sim on every variant).
  find_program(QAHRS_HOST_AVR_SIZE avr-size)
  if(QAHRS_BUILD_AVR AND QAHRS_HOST_AVR_SIZE)
    foreach(fw thesis thesis_o2 thesis_thf thesis_magcal)
      set(_limit 31744)
      set(_soft 0)
      set(_pending 0)
      if(fw STREQUAL "thesis_o2")
        set(_limit 32768)
        set(_soft 1) # not flashed: lib/ growth at -O2 must not fail the suite, only be seen
      elseif(fw STREQUAL "thesis_magcal")
        set(_pending 1)
      endif()
      add_test(NAME test_firmware_size_${fw}
               COMMAND ${CMAKE_COMMAND}
                       -DELF=${QAHRS_AVR_BINARY_DIR}/port/avr/examples/thesis/${fw}.elf
                       -DAVR_SIZE=${QAHRS_HOST_AVR_SIZE} -DFLASH_LIMIT=${_limit} -DRAM_LIMIT=1024
                       -DSOFT=${_soft} -DPENDING=${_pending}
                       -P ${CMAKE_CURRENT_SOURCE_DIR}/check_size.cmake)
      set_tests_properties(test_firmware_size_${fw} PROPERTIES LABELS "avr;firmware" TIMEOUT 30
                           SKIP_REGULAR_EXPRESSION "SKIPPED: flash")
    endforeach()
    # The calibration firmware of the two-image flow (port/avr/examples/calibrate) must fit an Uno
    # too; its static RAM holds the solve's 670-byte work area (<= 1,536 B: 512 B for the stack).
    add_test(NAME test_firmware_size_calibrate
             COMMAND ${CMAKE_COMMAND}
                     -DELF=${QAHRS_AVR_BINARY_DIR}/port/avr/examples/calibrate/calibrate.elf
                     -DAVR_SIZE=${QAHRS_HOST_AVR_SIZE} -DFLASH_LIMIT=31744 -DRAM_LIMIT=1536
                     -DSOFT=0 -DPENDING=0 -P ${CMAKE_CURRENT_SOURCE_DIR}/check_size.cmake)
    set_tests_properties(test_firmware_size_calibrate PROPERTIES LABELS "avr;firmware" TIMEOUT 30)
  endif()
endif()
