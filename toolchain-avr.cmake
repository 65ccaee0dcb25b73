# Cross-compiling qahrs for AVR with avr-gcc (Debian: gcc-avr, avr-libc, binutils-avr).
#   cmake -S . -B build-avr -DCMAKE_TOOLCHAIN_FILE=toolchain-avr.cmake [-DQAHRS_MCU=atmega328p] [-DF_CPU=16000000]
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR avr)
set(CMAKE_C_COMPILER avr-gcc)
set(CMAKE_CXX_COMPILER avr-g++)
set(CMAKE_ASM_COMPILER avr-gcc)
set(CMAKE_AR avr-ar CACHE FILEPATH "")
set(CMAKE_RANLIB avr-ranlib CACHE FILEPATH "")
find_program(AVR_OBJCOPY avr-objcopy REQUIRED)
find_program(AVR_SIZE avr-size REQUIRED)
find_program(AVR_NM avr-nm REQUIRED)
find_program(AVR_OBJDUMP avr-objdump)

set(QAHRS_MCU atmega328p CACHE STRING "AVR part (-mmcu)")
set(F_CPU 16000000 CACHE STRING "CPU clock in Hz")
# The shipping optimisation level: every on-target check (bit-exactness, cycle budgets) uses it.
set(QAHRS_AVR_OPT -O2 CACHE STRING "optimisation level of all AVR code")

set(CMAKE_C_FLAGS_INIT "-mmcu=${QAHRS_MCU} -DF_CPU=${F_CPU}UL ${QAHRS_AVR_OPT} -ffunction-sections -fdata-sections")
set(CMAKE_ASM_FLAGS_INIT "-mmcu=${QAHRS_MCU} -DF_CPU=${F_CPU}UL")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-mmcu=${QAHRS_MCU} -Wl,--gc-sections")
set(CMAKE_EXECUTABLE_SUFFIX ".elf")
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
