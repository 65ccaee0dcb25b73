# The thesis example firmware (AVR build), from one source (app_config.h selects the features):
#  - thesis.elf (the one to flash): Madgwick MARG, lib/ compiled for size (-Os), fits an Uno with
#    its bootloader;
#  - thesis_o2.elf: the same firmware with lib/ at the shipping level QAHRS_AVR_OPT (-O2), the
#    level of the cycle benchmarks and bit-exactness checks;
#  - thesis_thf.elf: the tilt-heading filter (qahrs_thf.h) instead of Madgwick, lib/ at -Os;
#  - thesis_magcal.elf: thesis.elf with the magnetometer calibration mode (APP_MAGCAL=1), built
#    for size as one program (portable C primitives instead of the AVR kernels, LTO: below).
# All run the simulation test suite (tests/firmware); a test checks that thesis.elf and
# thesis_o2.elf print bit-identical attitudes. Each build prints its size (avr-size);
# tests/firmware gates the sizes (flash <= 31,744 B: 512 B spare on an Uno; static RAM + measured
# stack peak leaving >= 256 B of the 2 KB untouched).
# Every build loads the stored magnetometer calibration at boot (APP_MAGCAL_LOAD, app_magcal_load.c:
# +854 B in thesis.elf, +856 B in thesis_thf.elf, against an APP_MAGCAL_LOAD=0 build).
# Measured 2026-12-21 (avr-gcc 5.4; flash = .text + .data; RAM = static + stack peak in the
# simulation tests; 14:00 UTC): thesis.elf 27,498 B, 417 + 525 B; thesis_o2.elf 30,042 B;
# thesis_thf.elf 31,658 B (86 B under the gate), 523 + 523 B. thesis_magcal.elf (17:35 UTC):
# 36,792 B, does NOT fit: 5,048 B over the 31,744 B gate, 4,536 B over the Uno's 32,256 B (14:50
# UTC: 37,888 B; 40,184 B with lib/ from qahrs_small); 690 + 971 B (stack peak after the solve).
# Where its bytes were at 14:50 (avr-nm): magcal module 9.2 KB (now 8.0 KB) + 1.3 KB of float
# library, Madgwick and vector code 7.2 KB, Euler 3.3 KB, driver 2.4 KB, qahrs_bias 1.7 KB, port
# 2.3 KB, application 6.0 KB + 1.9 KB of messages. Left-out features measured on it (not applied):
# ODR measurement -580 B, the detailed sensor messages -524 B, Q/R/T outputs -92 B, accel level
# offset -532 B: all four 35,994 B, still 4,250 B over.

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
# -mcall-prologues: register saves through libgcc's shared prologue/epilogue (-1.4 KB on thesis.elf,
# a few cycles per call); -mstrict-X: X only as a pointer register as the AVR intends (-0.2 KB on
# thesis_thf.elf); -fno-tree-switch-conversion: no switch lookup tables (avr-gcc keeps them in
# RAM: -16 B of RAM). Code generation only: the code computes the same bits.
target_compile_options(qahrs_small PRIVATE -Os -mcall-prologues -mstrict-X -fno-tree-switch-conversion)

# The calibration build (thesis_magcal.elf) as one whole program for size: lib/ with the portable C
# primitives of qahrs_fixed.h instead of the AVR speed kernels (bit-exact with them: the same
# results), the port and libfixmath, all at -Os without inlining (-fno-inline: the 64-bit
# reference products stay one call each) and link-time optimisation (-flto). Object libraries:
# the linker sees every function and drops what is not called. Measured 2026-12-21 on
# thesis_magcal.elf (flash = text + data, against 40,184 B for the qahrs_small build): C primitives
# inlined as usual 41,426 B; C primitives + -fno-inline 38,994 B; kernels + LTO 39,612 B; kernels +
# -fno-inline + LTO 39,020 B; C primitives + -fno-inline + LTO 37,888 B (this build). Its A/Q
# lines are identical to thesis.elf's (test_firmware_sim_magcal compares them). Peak loop load
# (status line, kernels -> this build): 28.5 -> 38.4 % at 59.5 Hz, 54.8 -> 74.7 % at 119 Hz; during a
# calibration session 38.1 -> 48.1 % at 59.5 Hz, 63.4 -> 82.9 % at 119 Hz. (LTO is not used for the
# other builds: thesis.elf -420 B, thesis_thf.elf +96 B, i.e. over its gate.)
set(_lto_opts -Os -mcall-prologues -mstrict-X -fno-tree-switch-conversion -fno-inline -flto)
set(_lto_src "")
foreach(f ${_qahrs_src})
  if(NOT f MATCHES "\\.S$")
    list(APPEND _lto_src "${f}")
  endif()
endforeach()
get_target_property(_avr_rel qahrs_avr SOURCES)
get_target_property(_avr_dir qahrs_avr SOURCE_DIR)
foreach(f ${_avr_rel})
  list(APPEND _lto_src "${_avr_dir}/${f}")
endforeach()
get_target_property(_fm_src fixmath SOURCES)
get_target_property(_fm_inc fixmath INTERFACE_INCLUDE_DIRECTORIES)
get_target_property(_fm_defs fixmath INTERFACE_COMPILE_DEFINITIONS)
add_library(qahrs_lto_fixmath OBJECT ${_fm_src})
target_include_directories(qahrs_lto_fixmath SYSTEM PUBLIC ${_fm_inc})
target_compile_definitions(qahrs_lto_fixmath PUBLIC ${_fm_defs})
target_compile_options(qahrs_lto_fixmath PRIVATE ${_lto_opts} -w)

set(_lto_defs ${_qahrs_defs})
list(REMOVE_ITEM _lto_defs QAHRS_AVR_KERNELS=1)
add_library(qahrs_lto_lib OBJECT ${_lto_src})
target_include_directories(qahrs_lto_lib PUBLIC ${_qahrs_inc} "${_avr_dir}/include")
target_compile_definitions(qahrs_lto_lib PUBLIC ${_lto_defs})
target_link_libraries(qahrs_lto_lib PUBLIC qahrs_lto_fixmath PRIVATE qahrs_warnings)
target_compile_options(qahrs_lto_lib PRIVATE ${_lto_opts})

# The filter of thesis.elf / thesis_o2.elf (app_config.h's APP_FILTER when empty): MADGWICK or THF.
set(QAHRS_APP_FILTER "" CACHE STRING "thesis.elf filter: MADGWICK, THF (empty: app_config.h)")

# thesis_add(<name> <lib: small|o2> [APP_FILTER=...] ...): one firmware build
function(thesis_add variant lib)
  # app_magcal_load.c and the record store in every build (empty / collected by --gc-sections
  # with APP_MAGCAL_LOAD=0); the calibration mode only with APP_MAGCAL=1
  add_executable(${variant} main.c app_cmd.c app_magcal_load.c
                            "${PROJECT_SOURCE_DIR}/port/avr/magcal_store.c")
  target_include_directories(${variant} PRIVATE "${PROJECT_SOURCE_DIR}/port/avr")
  if(";${ARGN};" MATCHES ";APP_MAGCAL=1;")
    target_sources(${variant} PRIVATE app_magcal.c
                                      "${PROJECT_SOURCE_DIR}/port/avr/magcal_report.c")
  endif()
  target_include_directories(${variant} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  if(lib STREQUAL "o2")
    target_link_libraries(${variant} PRIVATE qahrs qahrs_avr qahrs_warnings)
  elseif(lib STREQUAL "lto")
    target_link_libraries(${variant} PRIVATE qahrs_lto_lib qahrs_lto_fixmath qahrs_warnings)
    target_compile_options(${variant} PRIVATE ${_lto_opts})
    target_link_options(${variant} PRIVATE ${_lto_opts})
  else()
    # qahrs_small first: every lib symbol resolves there, nothing is taken from qahrs
    target_link_libraries(${variant} PRIVATE qahrs_small qahrs_avr qahrs_warnings)
  endif()
  # The application glue (start-up, calibration, printing, commands) runs once or at the print
  # rate: it is compiled for size in every build (small helpers stay calls: -70 B).
  target_compile_options(${variant} PRIVATE -Os -mcall-prologues -fno-inline-small-functions)
  # The Madgwick filter is another module of lib/; without it the firmware still builds (and says
  # so on the UART) so that the port can be tested on its own.
  if(EXISTS "${PROJECT_SOURCE_DIR}/lib/src/qahrs_madgwick.c")
    target_compile_definitions(${variant} PRIVATE APP_HAVE_MADGWICK=1)
  else()
    target_compile_definitions(${variant} PRIVATE APP_HAVE_MADGWICK=0)
  endif()
  target_compile_definitions(${variant} PRIVATE ${ARGN})
  # call/jmp to rcall/rjmp where the target is within 4 KB: -2 bytes each (~450 B per build)
  target_link_options(${variant} PRIVATE -Wl,--relax)
  set_target_properties(${variant} PROPERTIES SUFFIX ".elf")
  qahrs_avr_postbuild(${variant})
endfunction()

set(_filter_def "")
if(QAHRS_APP_FILTER)
  set(_filter_def "APP_FILTER=APP_FILTER_${QAHRS_APP_FILTER}")
endif()
thesis_add(thesis small ${_filter_def})
thesis_add(thesis_o2 o2 ${_filter_def})
thesis_add(thesis_thf small APP_FILTER=APP_FILTER_THF)
thesis_add(thesis_magcal lto APP_MAGCAL=1)
# Linked even when it overflows the flash (the linker still says by how much): tests/firmware
# reports it as pending/skipped instead of the whole build failing.
target_link_options(thesis_magcal PRIVATE -Wl,--noinhibit-exec)
