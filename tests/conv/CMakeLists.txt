# Conversion and calibration modules of lib/: Euler angles, units, bias, magnetometer model.
# Each test compares against double precision computed in the test itself.
if(NOT QAHRS_AVR)
  foreach(t euler units bias magmodel)
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.c")
      qahrs_add_host_test(test_conv_${t} SOURCES test_${t}.c LIBS qahrs PkgConfig::CMOCKA m
                          LABELS conv TIMEOUT 300)
    endif()
  endforeach()
  # the raw-count pipeline (fast and exact paths) against the double twin on simulated data
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/test_pipeline.c" AND TARGET qahrs_sim AND TARGET qahrs_double)
    qahrs_add_host_test(test_conv_pipeline SOURCES test_pipeline.c
                        LIBS qahrs qahrs_double qahrs_sim PkgConfig::CMOCKA m LABELS conv TIMEOUT 300)
  endif()
endif()

# On target: the same code in simavr at the shipping optimisation level, bit-exact with the host
# build, with exact cycle counts (firmware built by the nested AVR build).
if(QAHRS_AVR)
  add_executable(fw_conv fw_conv.c)
  target_include_directories(fw_conv PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
  target_link_libraries(fw_conv PRIVATE qahrs qahrs_warnings)
  set_target_properties(fw_conv PROPERTIES SUFFIX ".elf")
elseif(TARGET qahrs_avrsim AND QAHRS_BUILD_AVR)
  qahrs_add_host_test(test_conv_avr SOURCES test_conv_avr.c
                      LIBS qahrs qahrs_avrsim PkgConfig::CMOCKA m
                      ARGS "${QAHRS_AVR_BINARY_DIR}/tests/conv/fw_conv.elf" LABELS "conv;avr" TIMEOUT 300)
  # libsimavr 1.6 leaks its IRQ tables (nothing in its API frees them): LeakSanitizer is off for
  # this simavr runner only.
  set_property(TEST test_conv_avr APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
endif()
