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
