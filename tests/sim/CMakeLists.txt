if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_sim SOURCES test_sim.c LIBS qahrs_sim PkgConfig::CMOCKA m TIMEOUT 120)
endif()
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_sim_cli SOURCES test_sim_cli.c LIBS qahrs_sim PkgConfig::CMOCKA m
                      ARGS $<TARGET_FILE:qahrs-sim> TIMEOUT 60)
  add_dependencies(test_sim_cli qahrs-sim)
endif()
