# Tilt-heading filter (qahrs_thf): floating-point reference, BROAD evaluation, tests.
if(NOT QAHRS_AVR)
  # The reference design in double and float, one source (tests/thf/ref/thf_ref.c).
  add_library(qahrs_thf_ref_dbl STATIC ref/thf_ref.c)
  add_library(qahrs_thf_ref_flt STATIC ref/thf_ref.c)
  target_compile_definitions(qahrs_thf_ref_flt PRIVATE THF_REF_FLOAT=1)
  foreach(t qahrs_thf_ref_dbl qahrs_thf_ref_flt)
    target_include_directories(${t} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/ref")
    target_link_libraries(${t} PRIVATE qahrs_warnings PUBLIC m)
  endforeach()

  # BROAD loader + variant runner, shared by the evaluation tool and the tests.
  add_library(qahrs_thf_eval STATIC thf_broad.c thf_run.c)
  target_include_directories(qahrs_thf_eval PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(qahrs_thf_eval PUBLIC qahrs_thf_ref_dbl qahrs_thf_ref_flt qahrs m
                        PRIVATE qahrs_warnings)
  if(EXISTS "${PROJECT_SOURCE_DIR}/lib/include/qahrs/qahrs_thf.h")
    target_compile_definitions(qahrs_thf_eval PRIVATE THF_HAVE_FIXED=1)
  endif()

  add_executable(thf_broad_eval thf_broad_eval.c)
  target_link_libraries(thf_broad_eval PRIVATE qahrs_thf_eval qahrs_warnings)

  # Bit-identity evidence for refactorings of qahrs_thf.c: digests of the whole state after every
  # update over BROAD, random and special inputs (a tool to diff between builds, not a test).
  if(EXISTS "${PROJECT_SOURCE_DIR}/lib/include/qahrs/qahrs_thf.h")
    add_executable(thf_digest thf_digest.c)
    target_link_libraries(thf_digest PRIVATE qahrs_thf_eval qahrs qahrs_warnings)
    # The same tool with qahrs_thf.c compiled for size (its __OPTIMIZE_SIZE__ compact forms, as
    # in the example firmware): the archive comes first on the link line, so its qahrs_thf.o is
    # the one linked, not the library's.
    add_library(qahrs_thf_os STATIC "${PROJECT_SOURCE_DIR}/lib/src/qahrs_thf.c")
    target_compile_options(qahrs_thf_os PRIVATE -Os)
    target_link_libraries(qahrs_thf_os PUBLIC qahrs PRIVATE qahrs_warnings)
    add_executable(thf_digest_os thf_digest.c)
    target_link_libraries(thf_digest_os PRIVATE qahrs_thf_os qahrs_thf_eval qahrs qahrs_warnings)
    add_test(NAME test_thf_digest_os
             COMMAND ${CMAKE_COMMAND} -DA=$<TARGET_FILE:thf_digest> -DB=$<TARGET_FILE:thf_digest_os>
                     -DDIR=${QAHRS_BROAD_DIR} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/thf_digest
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/digest_compare.cmake)
    set_tests_properties(test_thf_digest_os PROPERTIES LABELS "host;thf" TIMEOUT 600)
  endif()
endif()

if(NOT QAHRS_AVR AND EXISTS "${PROJECT_SOURCE_DIR}/lib/include/qahrs/qahrs_thf.h")
  qahrs_add_host_test(test_thf SOURCES test_thf.c LIBS qahrs_thf_eval qahrs PkgConfig::CMOCKA m
                      TIMEOUT 300)
  # exit 77 when the BROAD cases were skipped (data absent): ctest shows "skipped", not "passed"
  set_tests_properties(test_thf PROPERTIES SKIP_RETURN_CODE 77)
endif()

# On target: the same filter in simavr at the shipping optimisation level must leave a state
# identical byte for byte to the host build's after every update (firmware from the nested AVR
# build); also prints the update's cycles and per-function profile.
if(QAHRS_AVR)
  add_executable(fw_thf fw_thf.c)
  target_include_directories(fw_thf PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
  target_link_libraries(fw_thf PRIVATE qahrs qahrs_warnings)
  set_target_properties(fw_thf PROPERTIES SUFFIX ".elf")
  # The same firmware with lib/ compiled for size as in the example firmware (qahrs_small, -Os:
  # the compact forms of qahrs_thf.c) must leave the same states too.
  if(TARGET qahrs_small)
    add_executable(fw_thf_os fw_thf.c)
    target_include_directories(fw_thf_os PRIVATE "${PROJECT_SOURCE_DIR}/bench/harness")
    target_link_libraries(fw_thf_os PRIVATE qahrs_small qahrs_warnings)
    set_target_properties(fw_thf_os PROPERTIES SUFFIX ".elf")
  endif()
elseif(TARGET qahrs_avrsim AND QAHRS_BUILD_AVR AND EXISTS "${PROJECT_SOURCE_DIR}/lib/include/qahrs/qahrs_thf.h")
  qahrs_add_host_test(test_thf_avr SOURCES test_thf_avr.c
                      LIBS qahrs_thf_eval qahrs qahrs_avrsim PkgConfig::CMOCKA m
                      ARGS "${QAHRS_AVR_BINARY_DIR}/tests/thf/fw_thf.elf" LABELS "thf;avr" TIMEOUT 600)
  # libsimavr 1.6 leaks its IRQ tables (nothing in its API frees them): LeakSanitizer is off for
  # this simavr runner only.
  set_property(TEST test_thf_avr APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
  set_tests_properties(test_thf_avr PROPERTIES SKIP_RETURN_CODE 77) # BROAD case skipped
  if(EXISTS "${PROJECT_SOURCE_DIR}/port/avr/examples/thesis/CMakeLists.txt")
    # lib/ at -Os (the example firmware's build): same byte-for-byte comparison
    add_test(NAME test_thf_avr_os COMMAND test_thf_avr "${QAHRS_AVR_BINARY_DIR}/tests/thf/fw_thf_os.elf")
    set_tests_properties(test_thf_avr_os PROPERTIES LABELS "host;thf;avr" TIMEOUT 600 SKIP_RETURN_CODE 77
                         ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0;QAHRS_SOURCE_DIR=${PROJECT_SOURCE_DIR};QAHRS_BROAD_DIR=${QAHRS_BROAD_DIR}")
  endif()
endif()
