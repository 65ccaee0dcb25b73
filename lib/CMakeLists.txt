# The portable fixed-point library. Every .c under src/ is part of it (helpers add files freely).
file(GLOB QAHRS_LIB_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.c")
add_library(qahrs STATIC ${QAHRS_LIB_SOURCES})
add_library(qahrs::qahrs ALIAS qahrs)
target_include_directories(qahrs PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(qahrs PUBLIC fixmath PRIVATE qahrs_warnings)
if(QAHRS_AVR)
  # System shim: tables in flash (see qahrs_port.h).
  target_include_directories(qahrs PUBLIC "${PROJECT_SOURCE_DIR}/port/avr/include")
  target_compile_definitions(qahrs PUBLIC QAHRS_PORT_HEADER="qahrs_port_avr.h")
  # magcal (issue 7): prologue/epilogue subroutines (mostly in the one-off float solve) keep the
  # module small for a few cycles per accepted sample; -mstrict-X (no X-register displacement
  # emulation) saves 74 B and 6 cycles (bench 2026-12-21).
  set_source_files_properties("${CMAKE_CURRENT_SOURCE_DIR}/src/qahrs_magcal.c" PROPERTIES
                              COMPILE_OPTIONS "-mcall-prologues;-mstrict-X")
  # Optional AVR assembly kernels (port/avr/kernels/*.S) replace the portable C primitives of
  # qahrs_fixed.h; they are bit-exact with them (checked in simavr by the tests).
  file(GLOB QAHRS_AVR_KERNELS CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/port/avr/kernels/*.S")
  option(QAHRS_USE_AVR_KERNELS "Use the AVR assembly kernels" ON)
  if(QAHRS_USE_AVR_KERNELS AND QAHRS_AVR_KERNELS)
    target_sources(qahrs PRIVATE ${QAHRS_AVR_KERNELS})
    target_compile_definitions(qahrs PUBLIC QAHRS_AVR_KERNELS=1)
  endif()
endif()
