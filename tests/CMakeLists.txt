# Host tests (CMocka, ctest). Each area keeps its tests in a subfolder with its own CMakeLists.txt;
# AVR-side test firmware lives in the same subfolders and branches on QAHRS_AVR.
if(NOT QAHRS_AVR)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
endif()
file(GLOB _test_dirs CONFIGURE_DEPENDS LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/*")
list(SORT _test_dirs)
foreach(d ${_test_dirs})
  if(IS_DIRECTORY "${d}" AND EXISTS "${d}/CMakeLists.txt")
    add_subdirectory("${d}")
  endif()
endforeach()
