# Replay tool: CSV reader, reference filter and engines (unit), and the qahrs-replay CLI
# (every bad-input case, header order, pipes, end-to-end on a simulated trajectory).
if(NOT QAHRS_AVR)
  qahrs_add_host_test(test_replay_core SOURCES test_replay_core.c
                      LIBS qahrs_replay_core PkgConfig::CMOCKA m LABELS replay)
  qahrs_add_host_test(test_replay_cli SOURCES test_replay_cli.c
                      LIBS qahrs_sim PkgConfig::CMOCKA m LABELS replay
                      ARGS $<TARGET_FILE:qahrs-replay>)
  add_dependencies(test_replay_cli qahrs-replay)
  # exit 77 when the BROAD case was skipped (data absent): ctest shows "skipped"
  set_tests_properties(test_replay_cli PROPERTIES SKIP_RETURN_CODE 77)
endif()
