# The float twin: one source compiled as qahrs_float (float, qahrs_flt_*) and, on the host,
# qahrs_double (double, qahrs_dbl_*), the reference the fixed-point library is tested against.
# On AVR only qahrs_float is built (avr-gcc's double is 32 bits anyway); the bench links it.
function(qahrs_add_real_library name is_double)
  add_library(${name} STATIC src/qahrs_real.c)
  target_include_directories(${name} PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include")
  target_compile_definitions(${name} PRIVATE QAHRS_REAL_DOUBLE=${is_double})
  target_link_libraries(${name} PRIVATE qahrs_warnings)
  target_link_libraries(${name} PUBLIC m) # libm (avr-libc's on AVR: sqrtf, atan2f)
endfunction()

qahrs_add_real_library(qahrs_float 0)
add_library(qahrs::float ALIAS qahrs_float)
if(NOT QAHRS_AVR)
  qahrs_add_real_library(qahrs_double 1)
  add_library(qahrs::double ALIAS qahrs_double)
endif()
