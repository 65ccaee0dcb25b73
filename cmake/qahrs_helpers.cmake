# Small helpers shared by the project's CMakeLists.

# qahrs_add_host_test(<name> SOURCES <src...> [LIBS <lib...>] [ARGS <arg...>] [LABELS <l...>] [TIMEOUT <s>])
# Builds a host test executable and registers it with ctest under <name>.
function(qahrs_add_host_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;ARGS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} qahrs_warnings)
  add_test(NAME ${name} COMMAND ${name} ${T_ARGS})
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  set_tests_properties(${name} PROPERTIES TIMEOUT ${T_TIMEOUT} LABELS "host;${T_LABELS}"
                       ENVIRONMENT "QAHRS_SOURCE_DIR=${PROJECT_SOURCE_DIR};QAHRS_BROAD_DIR=${QAHRS_BROAD_DIR}")
endfunction()

# Where the BROAD trials live (optional; tests that need them skip with a message when absent).
set(QAHRS_BROAD_DIR "${PROJECT_SOURCE_DIR}/../shared/data/broad" CACHE PATH "BROAD benchmark CSV trials")

# qahrs_avr_postbuild(<target>): .hex and size report for an AVR executable.
function(qahrs_avr_postbuild target)
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND ${AVR_OBJCOPY} -O ihex -R .eeprom $<TARGET_FILE:${target}> $<TARGET_FILE_DIR:${target}>/${target}.hex
    COMMAND ${AVR_SIZE} --mcu=${QAHRS_MCU} -C $<TARGET_FILE:${target}>
    VERBATIM)
endfunction()
