# Core tests (vectors, rsqrt, Madgwick) against double-precision references computed here
# (ref_madgwick_double.c: the 2010 report's equations, and the copied MadgwickAHRS.c variant).
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_vec SOURCES test_vec.c LIBS qahrs PkgConfig::CMOCKA m LABELS core)
  qahrs_add_host_test(test_madgwick SOURCES test_madgwick.c ref_madgwick_double.c
                      LIBS qahrs qahrs_sim PkgConfig::CMOCKA m LABELS core)
  qahrs_add_host_test(test_madgwick_precision SOURCES test_madgwick_precision.c ref_madgwick_double.c
                      LIBS qahrs qahrs_sim PkgConfig::CMOCKA m LABELS core)
  qahrs_add_host_test(test_madgwick_gyro_precision SOURCES test_madgwick_gyro_precision.c
                      LIBS qahrs PkgConfig::CMOCKA m LABELS core)
endif()

# On target: the same code in simavr at the shipping optimisation level, bit-exact with the host
# build, with exact cycle counts (firmware built by the nested AVR build).
if(QAHRS_AVR)
  add_executable(fw_core fw_core.c)
  target_include_directories(fw_core PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
  target_link_libraries(fw_core PRIVATE qahrs qahrs_warnings)
  set_target_properties(fw_core PROPERTIES SUFFIX ".elf")
  add_executable(fw_core_kernels fw_core_kernels.c)
  target_include_directories(fw_core_kernels PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
  target_link_libraries(fw_core_kernels PRIVATE qahrs qahrs_warnings)
  set_target_properties(fw_core_kernels PROPERTIES SUFFIX ".elf")
elseif(TARGET qahrs_avrsim AND QAHRS_BUILD_AVR)
  qahrs_add_host_test(test_core_avr SOURCES test_core_avr.c
                      LIBS qahrs qahrs_sim qahrs_avrsim PkgConfig::CMOCKA m
                      ARGS "${QAHRS_AVR_BINARY_DIR}/tests/core/fw_core.elf" LABELS "core;avr"
                      TIMEOUT 300)
  # libsimavr 1.6 leaks its IRQ tables (nothing in its API frees them): LeakSanitizer is off for
  # this simavr runner only.
  set_property(TEST test_core_avr APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  # Bit-exactness of the filter's speed kernels (port/avr/kernels/qahrs_mul24_avr.S) with their
  # C references, >= 100,000 vectors each (same leak note).
  # The nested AVR build links the assembly kernels when port/avr/kernels/*.S exist and its
  # QAHRS_USE_AVR_KERNELS is ON (default): the test then fails unless the firmware runs them.
  file(GLOB _core_kernel_sources "${PROJECT_SOURCE_DIR}/port/avr/kernels/*.S")
  if(_core_kernel_sources AND (NOT DEFINED QAHRS_USE_AVR_KERNELS OR QAHRS_USE_AVR_KERNELS))
    set(_core_expect_kernels 1)
  else()
    set(_core_expect_kernels 0)
  endif()
  qahrs_add_host_test(test_core_kernels_avr SOURCES test_core_kernels_avr.c
                      LIBS qahrs qahrs_avrsim PkgConfig::CMOCKA m
                      ARGS "${QAHRS_AVR_BINARY_DIR}/tests/core/fw_core_kernels.elf"
                           "--expect-kernels=${_core_expect_kernels}"
                      LABELS "core;avr" TIMEOUT 300)
  set_property(TEST test_core_kernels_avr APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
