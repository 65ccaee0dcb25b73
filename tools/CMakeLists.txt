# Host tools (replay, accuracy report, magnetometer calibration, ...). Each subfolder with a
# CMakeLists.txt is added; each one is host-only and guards itself with if(NOT QAHRS_AVR).
file(GLOB _tool_dirs CONFIGURE_DEPENDS LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/*")
list(SORT _tool_dirs)
foreach(d ${_tool_dirs})
  if(IS_DIRECTORY "${d}" AND EXISTS "${d}/CMakeLists.txt")
    add_subdirectory("${d}")
  endif()
endforeach()
