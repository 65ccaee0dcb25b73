# Flash/RAM budget of an AVR ELF:
#   cmake -DELF=... -DAVR_SIZE=... -DFLASH_LIMIT=... -DRAM_LIMIT=... [-DSOFT=1|-DPENDING=1]
#         -P check_size.cmake
# SOFT=1 reports a flash overflow without failing (for a build that is not flashed).
# PENDING=1: a variant that does not fit yet (linked anyway with --noinhibit-exec): over the
# limit it prints "SKIPPED" and how many bytes are missing (ctest: skipped, not passed).
execute_process(COMMAND "${AVR_SIZE}" -A "${ELF}" OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "avr-size failed on ${ELF} (nested AVR build missing?)")
endif()
foreach(sec text data bss)
  string(REGEX MATCH "\n\\.${sec}[ \t]+([0-9]+)" m "${out}")
  set(${sec} 0)
  if(m)
    set(${sec} ${CMAKE_MATCH_1})
  endif()
endforeach()
math(EXPR flash "${text} + ${data}")
math(EXPR ram "${data} + ${bss}")
math(EXPR flash_pct "${flash} * 1000 / 32768")
math(EXPR ram_pct "${ram} * 1000 / 2048")
message(STATUS "flash ${flash} B (${flash_pct} per mille of 32768; limit ${FLASH_LIMIT}), "
               "static RAM ${ram} B (${ram_pct} per mille of 2048; limit ${RAM_LIMIT})")
if(flash GREATER FLASH_LIMIT)
  math(EXPR over "${flash} - ${FLASH_LIMIT}")
  if(SOFT)
    # a build that is not meant for flashing: reported, not gated
    message(STATUS "WARNING: flash ${flash} B exceeds ${FLASH_LIMIT} B (reported only)")
  elseif(PENDING)
    message(STATUS "SKIPPED: flash ${flash} B exceeds ${FLASH_LIMIT} B by ${over} B: this variant "
                   "does not fit yet")
  else()
    message(FATAL_ERROR "flash ${flash} B exceeds ${FLASH_LIMIT} B")
  endif()
endif()
if(ram GREATER RAM_LIMIT)
  message(FATAL_ERROR "static RAM ${ram} B exceeds ${RAM_LIMIT} B")
endif()
