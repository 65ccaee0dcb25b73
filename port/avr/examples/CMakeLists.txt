# Example firmware for the ATmega328P (AVR build only; included from port/avr/CMakeLists.txt).
add_subdirectory(thesis)
