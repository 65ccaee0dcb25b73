if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_float_twin SOURCES test_float_twin.c
                      LIBS qahrs_double qahrs_float qahrs_sim PkgConfig::CMOCKA m TIMEOUT 120)
  # The float twin as built for AVR (-O2, avr-libc math) against the same source built for the host.
  if(QAHRS_BUILD_AVR AND TARGET qahrs_avrsim)
    qahrs_add_host_test(test_float_twin_avr SOURCES test_float_twin_avr.c
                        LIBS qahrs_avrsim qahrs_double qahrs_float qahrs_sim PkgConfig::CMOCKA m
                        ARGS "${QAHRS_AVR_BINARY_DIR}/tests/float/float_twin_fw.elf"
                        LABELS avr TIMEOUT 300)
    # libsimavr 1.6 leaks its IRQ tables (its API frees nothing): LeakSanitizer off for this test.
    set_property(TEST test_float_twin_avr APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  endif()
else()
  add_executable(float_twin_fw avr/float_twin_fw.c)
  target_include_directories(float_twin_fw PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
  target_link_libraries(float_twin_fw PRIVATE qahrs_float m qahrs_warnings)
  set_target_properties(float_twin_fw PROPERTIES SUFFIX ".elf")
endif()
