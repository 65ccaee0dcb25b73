# examples/consumer is a user project that pulls qahrs in with add_subdirectory. These tests
# configure and build it from scratch (host and AVR) and run the host build, which checks that
# the documented pipeline converges to the known attitude.
if(NOT QAHRS_AVR)
  add_test(NAME consumer_project_host_builds_and_converges
    COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
            "${PROJECT_SOURCE_DIR}/examples/consumer" "${CMAKE_CURRENT_BINARY_DIR}/host"
            --build-generator "${CMAKE_GENERATOR}"
            --build-options "-DLIBFIXMATH_SOURCE_DIR=${LIBFIXMATH_SOURCE_DIR}"
            --test-command "${CMAKE_CURRENT_BINARY_DIR}/host/consumer")
  set_tests_properties(consumer_project_host_builds_and_converges PROPERTIES
                       LABELS "host;consumer" TIMEOUT 300)
  if(QAHRS_BUILD_AVR)
    add_test(NAME consumer_project_avr_builds
      COMMAND ${CMAKE_CTEST_COMMAND} --build-and-test
              "${PROJECT_SOURCE_DIR}/examples/consumer" "${CMAKE_CURRENT_BINARY_DIR}/avr"
              --build-generator "${CMAKE_GENERATOR}"
              --build-options "-DLIBFIXMATH_SOURCE_DIR=${LIBFIXMATH_SOURCE_DIR}"
                              "-DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/toolchain-avr.cmake")
    set_tests_properties(consumer_project_avr_builds PROPERTIES LABELS "avr;consumer" TIMEOUT 300)
  endif()
endif()
