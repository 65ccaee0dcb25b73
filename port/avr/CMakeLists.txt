# ATmega328P port (AVR build) and the host-side parts that test it.
#  - qahrs_avr: SPI / USART / Timer0 tick / Timer1 loop / stack watermark / HAL instance.
#  - examples/thesis: the thesis application done right (firmware ELF, size report).
# Host build: nothing here; the virtual LSM9DS1 and the firmware tests live in tests/firmware
# and sim/vlsm9ds1 (built from tests/firmware/CMakeLists.txt).
if(QAHRS_AVR)
  add_library(qahrs_avr STATIC
    src/qahrs_avr_spi.c src/qahrs_avr_uart.c src/qahrs_avr_timer.c src/qahrs_avr_stack.c
    src/qahrs_avr_hal.c src/qahrs_avr_wdt.c src/qahrs_fmt.c)
  target_include_directories(qahrs_avr PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
  target_link_libraries(qahrs_avr PUBLIC qahrs PRIVATE qahrs_warnings)
  # Bus, UART and timer code waits on hardware (SPI bytes, baud rate): size matters, speed not.
  target_compile_options(qahrs_avr PRIVATE -Os)
  if(QAHRS_DEVELOPER)
    add_subdirectory(examples) # example firmware: built in qahrs' own tree, not for consumers
  endif()
endif()
