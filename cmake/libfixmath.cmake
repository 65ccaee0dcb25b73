# Builds libfixmath from its upstream source as the static library `fixmath`, with the same
# configuration on host and AVR so that host results predict AVR results.
#
# Source lookup order: -DLIBFIXMATH_SOURCE_DIR=..., $ENV{LIBFIXMATH_SOURCE_DIR},
# <source>/.deps/libfixmath (filled by scripts/deps.sh from Debian's source package, or upstream git).
#
# Configuration flags (PUBLIC, so every user of fix16.h sees the same ones):
#   FIXMATH_NO_CACHE     mandatory on AVR: the exp/sqrt/atan caches are arrays larger than the
#                        ATmega328P's 2 KB of RAM (one is over 32 KB). Also set on host for parity.
#   FIXMATH_NO_ROUNDING  libfixmath's rounding step in fix16_mul is miscompiled by avr-gcc 5.4 at
#                        -O1 and above (about half the products are 1 LSB off). Truncating
#                        multiply/divide are correct on both targets and identical bit for bit.
#                        qahrs' own hot-path arithmetic does not use fix16_mul at all (see
#                        lib/include/qahrs/qahrs_fixed.h); libfixmath serves for the type, constants,
#                        conversions and off-line helpers.
# Overflow detection (fix16_overflow) is kept: it is what turns bad input into a visible error.
# FIXMATH_OPTIMIZE_8BIT is not set: it changes algorithms, so host and AVR would differ.
set(QAHRS_FIXMATH_DEFINES FIXMATH_NO_CACHE FIXMATH_NO_ROUNDING)

if(NOT LIBFIXMATH_SOURCE_DIR)
  if(DEFINED ENV{LIBFIXMATH_SOURCE_DIR})
    set(LIBFIXMATH_SOURCE_DIR "$ENV{LIBFIXMATH_SOURCE_DIR}")
  else()
    set(LIBFIXMATH_SOURCE_DIR "${PROJECT_SOURCE_DIR}/.deps/libfixmath")
  endif()
endif()
if(NOT EXISTS "${LIBFIXMATH_SOURCE_DIR}/libfixmath/fix16.h")
  message(STATUS "qahrs: libfixmath source not found in ${LIBFIXMATH_SOURCE_DIR}; running scripts/deps.sh")
  execute_process(COMMAND bash "${PROJECT_SOURCE_DIR}/scripts/deps.sh" --fetch-only RESULT_VARIABLE _deps_rc)
endif()
if(NOT EXISTS "${LIBFIXMATH_SOURCE_DIR}/libfixmath/fix16.h")
  message(FATAL_ERROR "qahrs: libfixmath source not found. Run scripts/deps.sh or pass "
                      "-DLIBFIXMATH_SOURCE_DIR=<checkout of https://github.com/PetteriAimonen/libfixmath>")
endif()
set(LIBFIXMATH_SOURCE_DIR "${LIBFIXMATH_SOURCE_DIR}" CACHE PATH "libfixmath source tree" FORCE)

set(_fm "${LIBFIXMATH_SOURCE_DIR}/libfixmath")
if(TARGET fixmath)
  message(STATUS "qahrs: using the existing target fixmath (it must define ${QAHRS_FIXMATH_DEFINES})")
  return()
endif()
add_library(fixmath STATIC
  ${_fm}/fix16.c ${_fm}/fix16_exp.c ${_fm}/fix16_sqrt.c ${_fm}/fix16_str.c ${_fm}/fix16_trig.c
  ${_fm}/fract32.c ${_fm}/uint32.c)
target_include_directories(fixmath SYSTEM PUBLIC "${_fm}")
target_compile_definitions(fixmath PUBLIC ${QAHRS_FIXMATH_DEFINES})
# Third-party code: built with the project's optimisation and target flags, not its -Werror.
target_compile_options(fixmath PRIVATE -w)
add_library(libfixmath::fixmath ALIAS fixmath)
