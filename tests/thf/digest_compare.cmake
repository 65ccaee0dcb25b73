# test_thf_digest_os: run thf_digest (qahrs_thf.c as in the qahrs library, -O2) and thf_digest_os
# (qahrs_thf.c compiled at -Os: its compact forms) over the same inputs; their state digests must
# be identical line for line. Arguments: -DA=<thf_digest> -DB=<thf_digest_os> -DDIR=<BROAD dir>
# -DOUT=<scratch prefix>.
set(_arg "")
if(EXISTS "${DIR}")
  set(_arg "${DIR}")
endif()
foreach(t A B)
  execute_process(COMMAND "${${t}}" ${_arg} OUTPUT_FILE "${OUT}_${t}.txt" RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${${t}} failed (${rc})")
  endif()
endforeach()
file(READ "${OUT}_A.txt" a)
file(READ "${OUT}_B.txt" b)
if(NOT a STREQUAL b)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files "${OUT}_A.txt" "${OUT}_B.txt")
  message(FATAL_ERROR "state digests differ between -O2 and -Os builds of qahrs_thf.c: see ${OUT}_A.txt and ${OUT}_B.txt")
endif()
string(REGEX MATCH "total updates: [0-9]+" tot "${a}")
message(STATUS "qahrs_thf.c at -O2 and -Os: identical state digests (${tot}; init sweep and random runs included)")
