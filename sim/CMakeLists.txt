# The simulator: a host-only double-precision motion and sensor model (library qahrs_sim) and its
# command-line front end qahrs-sim (writes the CSV of qahrs_sim_write_csv to stdout).
if(NOT QAHRS_AVR)
  add_library(qahrs_sim STATIC src/qahrs_sim.c)
  add_library(qahrs::sim ALIAS qahrs_sim)
  target_include_directories(qahrs_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/include"
                             PRIVATE "${PROJECT_SOURCE_DIR}/lib/include") # qahrs_error.h only
  target_link_libraries(qahrs_sim PUBLIC m PRIVATE qahrs_warnings)

  add_executable(qahrs-sim cli/qahrs_sim_cli.c)
  target_include_directories(qahrs-sim PRIVATE "${PROJECT_SOURCE_DIR}/lib/include")
  target_link_libraries(qahrs-sim PRIVATE qahrs_sim qahrs_warnings)
endif()
