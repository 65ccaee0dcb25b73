# qahrs-magcal: calibrate a magnetometer from a logged CSV with the library's own integer code.
if(NOT QAHRS_AVR)
  add_executable(qahrs-magcal qahrs_magcal_main.c)
  target_link_libraries(qahrs-magcal PRIVATE qahrs m qahrs_warnings)
endif()
