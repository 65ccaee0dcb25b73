# BROAD error metric (analytic cases). The BROAD report itself is registered by
# tools/accuracy/CMakeLists.txt (tests accuracy_report and accuracy_reference_sanity).
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_accuracy_metric SOURCES test_accuracy_metric.c
                      LIBS qahrs_accuracy_metric PkgConfig::CMOCKA m LABELS accuracy)
endif()
