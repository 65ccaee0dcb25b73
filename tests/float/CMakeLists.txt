if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_float_twin SOURCES test_float_twin.c
                      LIBS qahrs_double qahrs_float qahrs_sim PkgConfig::CMOCKA m TIMEOUT 120)
endif()
