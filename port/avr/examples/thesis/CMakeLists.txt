# The thesis example firmware (AVR build), from one source in two builds:
#  - thesis.elf (the one to flash): lib/ compiled for size (-Os); it leaves room for more
#    features (the magnetometer calibration mode, say) on an Uno with its bootloader;
#  - thesis_o2.elf: the same firmware with lib/ at the shipping level QAHRS_AVR_OPT (-O2), the
#    level of the cycle benchmarks and bit-exactness checks.
# Both run the whole simulation test suite, and a test checks that they print bit-identical
# attitudes. Each build prints its size (avr-size); tests/firmware gates the sizes.

# lib/ compiled for size: the same sources, definitions and include paths as the qahrs target.
get_target_property(_qahrs_rel qahrs SOURCES)
get_target_property(_qahrs_dir qahrs SOURCE_DIR)
set(_qahrs_src "")
foreach(f ${_qahrs_rel})
  if(NOT IS_ABSOLUTE "${f}")
    set(f "${_qahrs_dir}/${f}")
  endif()
  list(APPEND _qahrs_src "${f}")
endforeach()
get_target_property(_qahrs_defs qahrs INTERFACE_COMPILE_DEFINITIONS)
get_target_property(_qahrs_inc qahrs INTERFACE_INCLUDE_DIRECTORIES)
add_library(qahrs_small STATIC ${_qahrs_src})
target_include_directories(qahrs_small PUBLIC ${_qahrs_inc})
target_compile_definitions(qahrs_small PUBLIC ${_qahrs_defs})
target_link_libraries(qahrs_small PUBLIC fixmath PRIVATE qahrs_warnings)
target_compile_options(qahrs_small PRIVATE -Os)

foreach(variant thesis thesis_o2)
  add_executable(${variant} main.c app_cmd.c)
  target_include_directories(${variant} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  if(variant STREQUAL "thesis_o2")
    target_link_libraries(${variant} PRIVATE qahrs qahrs_avr qahrs_warnings)
  else()
    # qahrs_small first: every lib symbol resolves there, nothing is taken from qahrs
    target_link_libraries(${variant} PRIVATE qahrs_small qahrs_avr qahrs_warnings)
  endif()
  # The application glue (start-up, calibration, printing, commands) runs once or at the print
  # rate: it is compiled for size in both builds.
  target_compile_options(${variant} PRIVATE -Os -mcall-prologues)
  # The Madgwick filter is another module of lib/; without it the firmware still builds (and says
  # so on the UART) so that the port can be tested on its own.
  if(EXISTS "${PROJECT_SOURCE_DIR}/lib/src/qahrs_madgwick.c")
    target_compile_definitions(${variant} PRIVATE APP_HAVE_MADGWICK=1)
  else()
    target_compile_definitions(${variant} PRIVATE APP_HAVE_MADGWICK=0)
  endif()
  set_target_properties(${variant} PROPERTIES SUFFIX ".elf")
  qahrs_avr_postbuild(${variant})
endforeach()
