# BROAD accuracy report: qahrs-accuracy (C, every built implementation) + plot_accuracy.py.
# One command:  cmake --build <build> --target accuracy_report   (also run by ctest).
if(NOT QAHRS_AVR)
  add_library(qahrs_accuracy_metric STATIC accuracy_metric.c)
  target_include_directories(qahrs_accuracy_metric PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(qahrs_accuracy_metric PUBLIC qahrs_replay_core m PRIVATE qahrs_warnings)

  add_executable(qahrs-accuracy qahrs_accuracy_main.c)
  target_link_libraries(qahrs-accuracy PRIVATE qahrs_accuracy_metric qahrs_replay_core qahrs_warnings)

  # Debian's python3 has matplotlib; a pyenv `python3` earlier in PATH may not.
  find_program(QAHRS_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT QAHRS_SYSTEM_PYTHON)
    find_program(QAHRS_SYSTEM_PYTHON python3)
  endif()
  set(QAHRS_ACCURACY_DIR "${CMAKE_BINARY_DIR}/accuracy")
  set(_report_cmd sh "${CMAKE_CURRENT_SOURCE_DIR}/run_report.sh" "$<TARGET_FILE:qahrs-accuracy>"
      "${QAHRS_SYSTEM_PYTHON}" "${CMAKE_CURRENT_SOURCE_DIR}/plot_accuracy.py" "${QAHRS_ACCURACY_DIR}"
      "${QAHRS_BROAD_DIR}")
  add_custom_target(accuracy_report COMMAND ${_report_cmd} target DEPENDS qahrs-accuracy USES_TERMINAL
                    COMMENT "BROAD accuracy report -> ${QAHRS_ACCURACY_DIR}")
  # The test: full report + plot, fails unless fixed == double within 0.05 deg total RMSE on
  # every trial; skipped (exit 77) when the BROAD data or the fixed implementation is absent.
  add_test(NAME accuracy_report COMMAND ${_report_cmd})
  set_tests_properties(accuracy_report PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                       LABELS "host;accuracy;broad")
  # Sanity of the double reference against the issue's figures (ref only: quick).
  add_test(NAME accuracy_reference_sanity
           COMMAND qahrs-accuracy --impl ref --check-ref 0.05 --broad-dir "${QAHRS_BROAD_DIR}"
                   --out-dir "${CMAKE_CURRENT_BINARY_DIR}/ref_sanity")
  set_tests_properties(accuracy_reference_sanity PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                       LABELS "host;accuracy;broad")
  # The checks above must be able to fail: with zero tolerance both must report FAIL.
  add_test(NAME accuracy_checks_can_fail
           COMMAND qahrs-accuracy --impl fixed,ref --filter marg --check-ref 0 --check-fixed 0
                   --broad-dir "${QAHRS_BROAD_DIR}" --out-dir "${CMAKE_CURRENT_BINARY_DIR}/can_fail")
  set_tests_properties(accuracy_checks_can_fail PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
                       PASS_REGULAR_EXPRESSION "FAIL ref sanity.*FAIL marg +285.7 Hz fixed-ref"
                       FAIL_REGULAR_EXPRESSION "AddressSanitizer|runtime error|LeakSanitizer"
                       LABELS "host;accuracy;broad")
endif()
