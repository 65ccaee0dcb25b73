# Magnetometer calibration: host tests (CMocka) with a double-precision session generator.
if(NOT QAHRS_AVR)
  add_library(qahrs_magcal_session STATIC magcal_session.c)
  target_include_directories(qahrs_magcal_session PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(qahrs_magcal_session PUBLIC m PRIVATE qahrs_warnings)
  qahrs_add_host_test(test_magcal SOURCES test_magcal.c
                      LIBS qahrs qahrs_magcal_session PkgConfig::CMOCKA m TIMEOUT 300)
endif()
if(NOT QAHRS_AVR AND TARGET qahrs-magcal)
  add_executable(magcal_gen_csv magcal_gen_csv.c)
  target_link_libraries(magcal_gen_csv PRIVATE qahrs_magcal_session qahrs_warnings)
  add_test(NAME test_magcal_cli
           COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/test_magcal_cli.sh" $<TARGET_FILE:magcal_gen_csv>
                   $<TARGET_FILE:qahrs-magcal> "${CMAKE_CURRENT_BINARY_DIR}/cli")
  set_tests_properties(test_magcal_cli PROPERTIES TIMEOUT 60 LABELS "host")
endif()
