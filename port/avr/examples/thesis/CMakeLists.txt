# The thesis example firmware (AVR build). Output: thesis.elf / thesis.hex and a size report.
add_executable(thesis main.c app_cmd.c)
target_include_directories(thesis PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(thesis PRIVATE qahrs_avr qahrs qahrs_warnings)
# The application glue (start-up, calibration, printing, commands) runs once or at the print rate:
# it is compiled for size. The per-sample path (driver reads, units, filter, Euler) is lib/ code
# at the shipping level QAHRS_AVR_OPT.
target_compile_options(thesis PRIVATE -Os -mcall-prologues)
# The Madgwick filter is another module of lib/; until it exists the firmware still builds (and
# says so on the UART) so that the port can be tested on its own.
if(EXISTS "${PROJECT_SOURCE_DIR}/lib/src/qahrs_madgwick.c")
  target_compile_definitions(thesis PRIVATE APP_HAVE_MADGWICK=1)
else()
  target_compile_definitions(thesis PRIVATE APP_HAVE_MADGWICK=0)
endif()
set_target_properties(thesis PROPERTIES SUFFIX ".elf")
qahrs_avr_postbuild(thesis)
