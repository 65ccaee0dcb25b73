if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_sim SOURCES test_sim.c LIBS qahrs_sim PkgConfig::CMOCKA m TIMEOUT 120)
endif()
