# Magnetometer calibration: host tests (CMocka) with a double-precision session generator.
if(NOT QAHRS_AVR)
  add_library(qahrs_magcal_session STATIC magcal_session.c)
  target_include_directories(qahrs_magcal_session PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(qahrs_magcal_session PUBLIC m PRIVATE qahrs_warnings)
  qahrs_add_host_test(test_magcal SOURCES test_magcal.c
                      LIBS qahrs qahrs_magcal_session PkgConfig::CMOCKA m TIMEOUT 300)
endif()
