# On-target (simavr) tests: AVR firmware is built by the nested AVR build, the host runners by the
# host build; each runner gets its ELF from ${QAHRS_AVR_BINARY_DIR}/tests/avr/.
if(QAHRS_AVR)
  add_executable(harness_fw harness_fw.c)
  target_include_directories(harness_fw PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
  target_link_libraries(harness_fw PRIVATE qahrs_warnings)
  set_target_properties(harness_fw PROPERTIES SUFFIX ".elf")
  add_executable(kernels_fw kernels_fw.c)
  target_include_directories(kernels_fw PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
  target_link_libraries(kernels_fw PRIVATE qahrs fixmath qahrs_warnings)
  set_target_properties(kernels_fw PROPERTIES SUFFIX ".elf")
  if(EXISTS "${PROJECT_SOURCE_DIR}/lib/src/qahrs_madgwick.c")
    add_executable(replay_fw replay_fw.c)
    target_include_directories(replay_fw PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
    target_link_libraries(replay_fw PRIVATE qahrs fixmath qahrs_warnings)
    set_target_properties(replay_fw PROPERTIES SUFFIX ".elf")
  endif()
else()
  if(TARGET qahrs_avrsim AND QAHRS_BUILD_AVR)
    set(_fw "${QAHRS_AVR_BINARY_DIR}/tests/avr")
    qahrs_add_host_test(test_avrsim_harness SOURCES test_avrsim_harness.c
                        LIBS qahrs_avrsim PkgConfig::CMOCKA ARGS "${_fw}/harness_fw.elf"
                        LABELS avr TIMEOUT 60)
    # libsimavr 1.6 leaks its IRQ tables (avr_init_irq, avr_irq_register_notify; nothing to free
    # them in its API): LeakSanitizer would fail every simavr runner, so it is off for these only.
    set_property(TEST test_avrsim_harness APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
    # The nested AVR build links the assembly kernels when port/avr/kernels/*.S exist and its
    # option QAHRS_USE_AVR_KERNELS is ON (the default; the host does not pass it down): the test
    # then fails unless the firmware really runs them (else it would compare C with C).
    file(GLOB _kernel_sources "${PROJECT_SOURCE_DIR}/port/avr/kernels/*.S")
    if(_kernel_sources AND (NOT DEFINED QAHRS_USE_AVR_KERNELS OR QAHRS_USE_AVR_KERNELS))
      set(_expect_kernels 1)
    else()
      set(_expect_kernels 0)
    endif()
    qahrs_add_host_test(test_kernels_avr SOURCES test_kernels_avr.c
                        LIBS qahrs_avrsim qahrs fixmath PkgConfig::CMOCKA
                        ARGS "${_fw}/kernels_fw.elf" "--expect-kernels=${_expect_kernels}"
                        LABELS avr TIMEOUT 300)
    set_property(TEST test_kernels_avr APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
    if(EXISTS "${PROJECT_SOURCE_DIR}/lib/src/qahrs_madgwick.c" AND TARGET qahrs_sim)
      qahrs_add_host_test(test_host_equals_avr SOURCES test_host_equals_avr.c
                          LIBS qahrs_avrsim qahrs qahrs_sim fixmath PkgConfig::CMOCKA m
                          ARGS "${_fw}/replay_fw.elf" LABELS avr TIMEOUT 300)
      set_property(TEST test_host_equals_avr APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
      # exit 77 when the BROAD case was skipped (data absent): ctest shows "skipped"
      set_tests_properties(test_host_equals_avr PROPERTIES SKIP_RETURN_CODE 77)
    endif()
  endif()
endif()
