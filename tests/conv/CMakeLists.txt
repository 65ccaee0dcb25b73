# Conversion and calibration modules of lib/: Euler angles, units, bias, magnetometer model.
# Each test compares against double precision computed in the test itself.
if(NOT QAHRS_AVR)
  foreach(t euler units bias magmodel)
    if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/test_${t}.c")
      qahrs_add_host_test(test_conv_${t} SOURCES test_${t}.c LIBS qahrs PkgConfig::CMOCKA m
                          LABELS conv TIMEOUT 300)
    endif()
  endforeach()
endif()
