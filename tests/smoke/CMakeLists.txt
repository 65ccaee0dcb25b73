if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_fixed_primitives SOURCES test_fixed_primitives.c
                      LIBS qahrs PkgConfig::CMOCKA m)
endif()
