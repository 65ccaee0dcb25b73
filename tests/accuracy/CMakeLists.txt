# BROAD error metric (analytic cases). The BROAD report itself is registered by
# tools/accuracy/CMakeLists.txt (tests accuracy_report and accuracy_reference_sanity).
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_accuracy_metric SOURCES test_accuracy_metric.c
                      LIBS qahrs_accuracy_metric PkgConfig::CMOCKA m LABELS accuracy)
endif()
if(NOT QAHRS_AVR)
  # qahrs-accuracy's command line: help, and usage errors exit 2 (not a crash, not a report).
  add_test(NAME accuracy_cli_help COMMAND qahrs-accuracy --help)
  set_tests_properties(accuracy_cli_help PROPERTIES PASS_REGULAR_EXPRESSION "usage: qahrs-accuracy"
                       FAIL_REGULAR_EXPRESSION "AddressSanitizer|runtime error|LeakSanitizer"
                       LABELS "host;accuracy")
  add_test(NAME accuracy_cli_usage_errors
           COMMAND sh -c "for a in '--bogus 1' '--decimate 1' '--decimate x' '--impl quantum' '--filter kalman' '--check-fixed -1' '--beta'; do \"$0\" $a >/dev/null 2>&1; rc=$?; [ $rc -eq 2 ] || { echo \"qahrs-accuracy $a: exit $rc, expected 2\"; exit 1; }; done; echo ok"
                   $<TARGET_FILE:qahrs-accuracy>)
  set_tests_properties(accuracy_cli_usage_errors PROPERTIES PASS_REGULAR_EXPRESSION "^ok"
                       FAIL_REGULAR_EXPRESSION "AddressSanitizer|runtime error|LeakSanitizer"
                       LABELS "host;accuracy")
endif()
