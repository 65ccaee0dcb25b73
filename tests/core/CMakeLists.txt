# Core tests (vectors, rsqrt, Madgwick) against double-precision references computed here.
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_madgwick_precision SOURCES test_madgwick_precision.c ref_madgwick_double.c
                      LIBS qahrs qahrs_sim PkgConfig::CMOCKA m LABELS core)
endif()
