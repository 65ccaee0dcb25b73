# simavr cycle benchmark: host harness + runner (host build), bench firmware (AVR build).
# See bench/README.md.
if(NOT QAHRS_AVR)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(SIMAVR IMPORTED_TARGET simavr)
  pkg_check_modules(LIBELF IMPORTED_TARGET libelf)
  if(SIMAVR_FOUND AND LIBELF_FOUND)
    # Reusable libsimavr harness (qahrs_avrsim.h): other tests link `qahrs_avrsim`.
    add_library(qahrs_avrsim STATIC harness/qahrs_avrsim.c)
    target_include_directories(qahrs_avrsim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/harness")
    target_link_libraries(qahrs_avrsim PUBLIC PkgConfig::SIMAVR PkgConfig::LIBELF
                          PRIVATE qahrs_warnings)
  else()
    message(WARNING "qahrs: libsimavr-dev/libelf-dev not found: no simavr harness, bench or AVR tests")
  endif()
endif()
