cmake_minimum_required(VERSION 3.20)
project(qahrs VERSION 0.1.0 DESCRIPTION "Fixed-point attitude estimation for 8-bit microcontrollers"
        LANGUAGES C ASM)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

if(CMAKE_SYSTEM_PROCESSOR STREQUAL "avr" OR CMAKE_C_COMPILER MATCHES "avr-gcc")
  set(QAHRS_AVR ON)
else()
  set(QAHRS_AVR OFF)
endif()

# Used as a subproject (add_subdirectory / FetchContent), qahrs builds only what a firmware or
# host program links: qahrs (the fixed-point library), qahrs_float (the float twin) and, on AVR,
# qahrs_avr (the ATmega328P port). Tests, tools, bench and the nested AVR build are for qahrs' own
# development; QAHRS_DEVELOPER turns them on.
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(_qahrs_top ON)
else()
  set(_qahrs_top OFF)
endif()
option(QAHRS_DEVELOPER "Build qahrs' tests, tools, bench and nested AVR build" ${_qahrs_top})

# Warnings are errors on both targets, for qahrs' own code (link `qahrs_warnings`).
add_library(qahrs_warnings INTERFACE)
target_compile_options(qahrs_warnings INTERFACE
  -Wall -Wextra -Werror -Wshadow -Wundef -Wstrict-prototypes -Wmissing-prototypes
  -Wdouble-promotion -Wvla -Wpointer-arith)

if(NOT QAHRS_AVR)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
  endif()
  option(QAHRS_SANITIZE "Build host code with AddressSanitizer + UndefinedBehaviorSanitizer" ${QAHRS_DEVELOPER})
  if(QAHRS_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
    add_link_options(-fsanitize=address,undefined)
  endif()
endif()

include(cmake/libfixmath.cmake)
include(cmake/qahrs_helpers.cmake)

if(NOT QAHRS_AVR AND QAHRS_DEVELOPER)
  enable_testing()
  # The AVR half of the project (port, firmware, bench firmware) is built by a nested
  # cross build in <build>/avr so that one host build + ctest covers everything.
  find_program(QAHRS_AVR_GCC avr-gcc)
  if(QAHRS_AVR_GCC)
    set(_avr_default ON)
  else()
    set(_avr_default OFF)
  endif()
  option(QAHRS_BUILD_AVR "Also cross-build the AVR parts (needs avr-gcc) and run simavr tests" ${_avr_default})
  # CI sets QAHRS_REQUIRE_AVR=ON: a machine without the AVR toolchain or libsimavr then fails to
  # configure instead of silently dropping every on-target test and cycle gate.
  option(QAHRS_REQUIRE_AVR "Fail if the AVR toolchain or libsimavr is missing" OFF)
  if(QAHRS_REQUIRE_AVR)
    find_package(PkgConfig)
    if(PkgConfig_FOUND)
      pkg_check_modules(QAHRS_SIMAVR_CHECK QUIET simavr)
    endif()
    if(NOT QAHRS_AVR_GCC OR NOT QAHRS_BUILD_AVR OR NOT QAHRS_SIMAVR_CHECK_FOUND)
      message(FATAL_ERROR "qahrs: QAHRS_REQUIRE_AVR is ON but avr-gcc (${QAHRS_AVR_GCC}), "
                          "QAHRS_BUILD_AVR (${QAHRS_BUILD_AVR}) or pkg-config simavr "
                          "(needs libsimavr-dev libelf-dev) is missing: run scripts/deps.sh")
    endif()
  endif()
  set(QAHRS_MCU atmega328p CACHE STRING "AVR part for the nested AVR build")
  set(F_CPU 16000000 CACHE STRING "AVR CPU clock in Hz for the nested AVR build")
  set(QAHRS_AVR_OPT -O2 CACHE STRING "AVR optimisation level (the shipping level)")
  set(QAHRS_AVR_BINARY_DIR "${CMAKE_BINARY_DIR}/avr")
endif()

# Each area owns its CMakeLists.txt and branches on QAHRS_AVR itself.
if(QAHRS_DEVELOPER)
  set(_qahrs_dirs lib port/avr float sim tools bench tests)
else()
  set(_qahrs_dirs lib port/avr float)
endif()
foreach(dir ${_qahrs_dirs})
  if(EXISTS "${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

# The nested AVR build runs after the host subdirectories are known: host targets that generate
# files for the AVR build (input tables, say) register themselves with
#   set_property(GLOBAL APPEND PROPERTY QAHRS_AVR_PREREQS <target>)
# and the AVR build finds their output under QAHRS_HOST_BINARY_DIR.
if(NOT QAHRS_AVR AND QAHRS_DEVELOPER AND QAHRS_BUILD_AVR)
  get_property(_avr_prereqs GLOBAL PROPERTY QAHRS_AVR_PREREQS)
  include(ExternalProject)
  ExternalProject_Add(qahrs_avr
    SOURCE_DIR "${PROJECT_SOURCE_DIR}"
    BINARY_DIR "${QAHRS_AVR_BINARY_DIR}"
    CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${PROJECT_SOURCE_DIR}/toolchain-avr.cmake
               -DLIBFIXMATH_SOURCE_DIR=${LIBFIXMATH_SOURCE_DIR}
               -DQAHRS_MCU=${QAHRS_MCU} -DF_CPU=${F_CPU} -DQAHRS_AVR_OPT=${QAHRS_AVR_OPT}
               -DQAHRS_HOST_BINARY_DIR=${CMAKE_BINARY_DIR}
               -DQAHRS_APP_FILTER=${QAHRS_APP_FILTER}
               -DCMAKE_EXPORT_COMPILE_COMMANDS=ON
    DEPENDS ${_avr_prereqs}
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON
    USES_TERMINAL_BUILD ON)
endif()
