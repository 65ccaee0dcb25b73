# qahrs-replay (host tool) and the replay core library shared with the accuracy report and tests.
if(NOT QAHRS_AVR)
  add_library(qahrs_replay_core STATIC replay_csv.c replay_ref.c replay_engine.c)
  target_include_directories(qahrs_replay_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(qahrs_replay_core PUBLIC m PRIVATE qahrs_warnings)

  # Implementations are plugged in as they exist in the tree (the core fixed-point filter and
  # the float twin are written in parallel; the reference in this folder is always there).
  file(GLOB _mw CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/lib/src/*madgwick*.c")
  file(GLOB _eu CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/lib/src/*euler*.c")
  if(_mw AND _eu)
    target_link_libraries(qahrs_replay_core PUBLIC qahrs)
    target_compile_definitions(qahrs_replay_core PUBLIC QAHRS_REPLAY_HAVE_FIXED=1)
  else()
    message(STATUS "qahrs-replay: lib/ Madgwick or Euler source missing: --impl fixed disabled")
    target_compile_definitions(qahrs_replay_core PUBLIC QAHRS_REPLAY_HAVE_FIXED=0)
  endif()
  if(TARGET qahrs_float AND TARGET qahrs_double)
    target_link_libraries(qahrs_replay_core PUBLIC qahrs_float qahrs_double)
    target_compile_definitions(qahrs_replay_core PUBLIC QAHRS_REPLAY_HAVE_FLOAT=1)
  else()
    message(STATUS "qahrs-replay: float twin (qahrs_float/qahrs_double) missing: --impl float|double disabled")
    target_compile_definitions(qahrs_replay_core PUBLIC QAHRS_REPLAY_HAVE_FLOAT=0)
  endif()

  # Second filter (issue 6): the tilt-heading filter in lib/ (fixed) and its floating-point
  # reference in tests/thf/ref (double/float; targets defined later in the tree, linked by name).
  file(GLOB _thf CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/lib/src/*thf*.c")
  if(_thf AND EXISTS "${PROJECT_SOURCE_DIR}/lib/include/qahrs/qahrs_thf.h")
    target_link_libraries(qahrs_replay_core PUBLIC qahrs)
    target_compile_definitions(qahrs_replay_core PUBLIC QAHRS_REPLAY_HAVE_THF_FIXED=1)
  else()
    message(STATUS "qahrs-replay: lib/ tilt-heading filter missing: --filter thf --impl fixed disabled")
    target_compile_definitions(qahrs_replay_core PUBLIC QAHRS_REPLAY_HAVE_THF_FIXED=0)
  endif()
  # The reference targets are defined after tools/ (in tests/thf): test for them at generate
  # time, so a rename there disables the THF float/double engines instead of breaking the link.
  set(_thf_ref "$<AND:$<TARGET_EXISTS:qahrs_thf_ref_dbl>,$<TARGET_EXISTS:qahrs_thf_ref_flt>>")
  target_link_libraries(qahrs_replay_core PUBLIC
                        "$<${_thf_ref}:qahrs_thf_ref_dbl>" "$<${_thf_ref}:qahrs_thf_ref_flt>")
  target_compile_definitions(qahrs_replay_core PUBLIC
                             "$<IF:${_thf_ref},QAHRS_REPLAY_HAVE_THF_REF=1,QAHRS_REPLAY_HAVE_THF_REF=0>")

  add_executable(qahrs-replay qahrs_replay_main.c)
  target_link_libraries(qahrs-replay PRIVATE qahrs_replay_core qahrs_warnings)
endif()
