# The calibration firmware for an Uno (ATmega328P + LSM9DS1): the on-device magnetometer
# calibration (qahrs_magcal) with its EEPROM record, as a program of its own because the mode does
# not fit next to the attitude application (thesis_magcal.elf, port/avr/README.md). Flash
# calibrate.hex, calibrate (`cal`, rotate, `end`), then flash the thesis firmware, which loads the
# record at boot. calibrate_corrupt.elf is the same program with an EEPROM image holding a record
# whose CRC does not match (the bad-CRC boot of tests/magcal/test_magcal_firmware).
foreach(_v calibrate calibrate_corrupt)
  add_executable(${_v} calibrate.c "${PROJECT_SOURCE_DIR}/port/avr/magcal_store.c"
                       "${PROJECT_SOURCE_DIR}/port/avr/magcal_report.c")
  target_include_directories(${_v} PRIVATE "${PROJECT_SOURCE_DIR}/port/avr")
  target_link_libraries(${_v} PRIVATE qahrs qahrs_avr qahrs_warnings)
  target_link_options(${_v} PRIVATE "-Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${_v}.map")
  set_target_properties(${_v} PROPERTIES SUFFIX ".elf")
endforeach()
target_compile_definitions(calibrate_corrupt PRIVATE MCF_PRELOAD_CORRUPT=1)
qahrs_avr_postbuild(calibrate)
