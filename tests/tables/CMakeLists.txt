# Generated tables still match their generators: lib/src/qahrs_euler.c's PROGMEM tables were pasted
# from tests/conv/gen_euler_tables.py; this test regenerates them and compares entry by entry
# (needs Debian's /usr/bin/python3 with numpy; not registered without it).
if(NOT QAHRS_AVR AND EXISTS /usr/bin/python3
   AND EXISTS "${PROJECT_SOURCE_DIR}/tests/conv/gen_euler_tables.py"
   AND EXISTS "${PROJECT_SOURCE_DIR}/lib/src/qahrs_euler.c")
  add_test(NAME test_euler_tables_match_generator
           COMMAND /usr/bin/python3 "${CMAKE_CURRENT_SOURCE_DIR}/check_euler_tables.py"
                   "${PROJECT_SOURCE_DIR}/tests/conv/gen_euler_tables.py"
                   "${PROJECT_SOURCE_DIR}/lib/src/qahrs_euler.c")
  set_tests_properties(test_euler_tables_match_generator PROPERTIES TIMEOUT 60
                       LABELS "host;tables")
endif()
