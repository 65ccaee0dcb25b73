# simavr cycle benchmark (see bench/README.md):
#  host build: harness library qahrs_avrsim, trajectory generator bench_gen (-> bench_traj.h for
#              the AVR build), runner bench_runner, target bench_report, ctest gates;
#  AVR build:  one bench firmware per op group, bench_<impl>_<group>.elf from fw/ops_<impl>_<group>.c.
set(QAHRS_BENCH_BUDGETS "${CMAKE_CURRENT_SOURCE_DIR}/budgets.txt")

if(NOT QAHRS_AVR)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(SIMAVR IMPORTED_TARGET simavr)
  pkg_check_modules(LIBELF IMPORTED_TARGET libelf)
  if(NOT (SIMAVR_FOUND AND LIBELF_FOUND))
    message(WARNING "qahrs: libsimavr-dev/libelf-dev not found: no simavr harness, bench or AVR tests")
    return()
  endif()
  # Reusable libsimavr harness (qahrs_avrsim.h): other tests link `qahrs_avrsim`.
  add_library(qahrs_avrsim STATIC harness/qahrs_avrsim.c)
  target_include_directories(qahrs_avrsim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/harness")
  target_link_libraries(qahrs_avrsim PUBLIC PkgConfig::SIMAVR PkgConfig::LIBELF
                        PRIVATE qahrs_warnings)

  # Input trajectory for the AVR bench, generated with the simulator at build time.
  add_executable(bench_gen gen/bench_gen.c)
  target_link_libraries(bench_gen PRIVATE qahrs_sim qahrs qahrs_warnings)
  set(_traj "${CMAKE_CURRENT_BINARY_DIR}/bench_traj.h")
  add_custom_command(OUTPUT "${_traj}" COMMAND bench_gen "${_traj}" 256 DEPENDS bench_gen
                     COMMENT "bench: generating the PROGMEM trajectory (qahrs_sim)" VERBATIM)
  add_custom_target(bench_traj DEPENDS "${_traj}")
  set_property(GLOBAL APPEND PROPERTY QAHRS_AVR_PREREQS bench_traj)

  add_executable(bench_runner runner/bench_runner.c)
  target_link_libraries(bench_runner PRIVATE qahrs_avrsim qahrs_warnings)

  if(QAHRS_BUILD_AVR)
    set(_fwdir "${QAHRS_AVR_BINARY_DIR}/bench")
    # One firmware per op group (bench/fw/ops_<impl>_<group>.c -> bench_<impl>_<group>.elf), so
    # that every group fits the 32 KB flash next to the trajectory.
    file(GLOB _ops CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fw/ops_*.c")
    list(SORT _ops)
    set(_args "")
    foreach(o ${_ops})
      get_filename_component(_n "${o}" NAME_WE)
      string(REGEX REPLACE "^ops_" "" _n "${_n}")
      list(APPEND _args --elf "${_fwdir}/bench_${_n}.elf" --map "${_fwdir}/bench_${_n}.map")
    endforeach()
    list(APPEND _args
              --budgets "${QAHRS_BENCH_BUDGETS}"
              --json "${CMAKE_CURRENT_BINARY_DIR}/bench_report.json"
              --csv "${CMAKE_CURRENT_BINARY_DIR}/bench_report.csv")
    # `cmake --build <dir> --target bench_report` (run.sh bench): build everything, print the report.
    add_custom_target(bench_report
      COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=0 $<TARGET_FILE:bench_runner> ${_args}
      DEPENDS bench_runner qahrs_avr USES_TERMINAL VERBATIM)
    # ctest gates: fail when an op exceeds a budget marked `gate` in budgets.txt.
    add_test(NAME bench_gate COMMAND bench_runner ${_args} --gate)
    # libsimavr 1.6 leaks its IRQ tables (nothing in its API frees them): LeakSanitizer off here.
    set_tests_properties(bench_gate PROPERTIES TIMEOUT 300 LABELS "avr;bench"
                         ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
    # The gate cannot be lost silently: a gate line naming no measured op (typo, renamed op) fails.
    list(FIND _args --budgets _bi)
    math(EXPR _bi "${_bi} + 1")
    set(_typo_args ${_args})
    list(REMOVE_AT _typo_args ${_bi})
    list(INSERT _typo_args ${_bi} "${CMAKE_CURRENT_SOURCE_DIR}/runner/budgets_typo_test.txt")
    list(FILTER _typo_args EXCLUDE REGEX "^--(json|csv)$|bench_report\\.(json|csv)$")
    add_test(NAME bench_gate_fails_on_unknown_op COMMAND bench_runner ${_typo_args} --gate)
    set_tests_properties(bench_gate_fails_on_unknown_op PROPERTIES TIMEOUT 300 LABELS "avr;bench"
                         ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0"
                         PASS_REGULAR_EXPRESSION "madgwick_mrag .*FAIL[^\n]*\n.*gate violations: 1\n")
  endif()
else()
  set(_traj_dir "${QAHRS_HOST_BINARY_DIR}/bench")
  if(NOT QAHRS_HOST_BINARY_DIR OR NOT EXISTS "${_traj_dir}/bench_traj.h")
    message(STATUS "qahrs bench: no bench_traj.h from a host build; bench firmware not built")
    return()
  endif()
  # Which library modules exist yet (ops of missing modules report "missing").
  set(_have "")
  foreach(m madgwick euler units bias magmodel vec)
    string(TOUPPER ${m} _M)
    if(EXISTS "${PROJECT_SOURCE_DIR}/lib/src/qahrs_${m}.c")
      list(APPEND _have BENCH_HAVE_${_M}=1)
    else()
      list(APPEND _have BENCH_HAVE_${_M}=0)
    endif()
  endforeach()
  # One firmware per op group: bench/fw/ops_<impl>_<group>.c -> bench_<impl>_<group>.elf.
  file(GLOB _ops CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/fw/ops_*.c")
  foreach(o ${_ops})
    get_filename_component(_n "${o}" NAME_WE)
    string(REGEX REPLACE "^ops_" "" _n "${_n}")
    set(_gdir "${CMAKE_CURRENT_BINARY_DIR}/gen_${_n}")
    file(WRITE "${_gdir}/bench_groups.h.tmp"
         "/* generated from bench/fw/ops_${_n}.c */\n#define BENCH_GROUPS BENCH_GROUP(${_n})\n")
    file(COPY_FILE "${_gdir}/bench_groups.h.tmp" "${_gdir}/bench_groups.h" ONLY_IF_DIFFERENT)
    set(_t bench_${_n})
    add_executable(${_t} fw/bench_main.c "${o}")
    target_include_directories(${_t} PRIVATE "${_gdir}" "${_traj_dir}"
                               "${CMAKE_CURRENT_SOURCE_DIR}/fw" "${CMAKE_CURRENT_SOURCE_DIR}/harness")
    target_compile_definitions(${_t} PRIVATE ${_have})
    target_link_libraries(${_t} PRIVATE qahrs_warnings)
    target_link_options(${_t} PRIVATE "-Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${_t}.map")
    set_target_properties(${_t} PROPERTIES SUFFIX ".elf")
    if(_n MATCHES "^float_")
      target_link_libraries(${_t} PRIVATE qahrs_float m)
    else()
      target_link_libraries(${_t} PRIVATE qahrs fixmath)
    endif()
  endforeach()
endif()
