# A minimal user project that consumes qahrs with add_subdirectory (FetchContent works the same).
# Host:  cmake -S examples/consumer -B build-consumer && cmake --build build-consumer && build-consumer/consumer
# AVR:   cmake -S examples/consumer -B build-consumer-avr -DCMAKE_TOOLCHAIN_FILE=<qahrs>/toolchain-avr.cmake
cmake_minimum_required(VERSION 3.20)
project(qahrs_consumer C ASM)

set(QAHRS_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../.." CACHE PATH "qahrs source tree")
add_subdirectory("${QAHRS_DIR}" qahrs)

add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE qahrs::qahrs)
