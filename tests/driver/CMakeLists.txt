# LSM9DS1 driver on a fake register-file bus (host only).
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_lsm9ds1 SOURCES test_lsm9ds1.c fake_lsm9ds1_bus.c
                      LIBS qahrs PkgConfig::CMOCKA m TIMEOUT 60 LABELS driver)
endif()
