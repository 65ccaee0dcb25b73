# Example firmware for the ATmega328P (AVR build only; included from port/avr/CMakeLists.txt).
add_subdirectory(thesis)
add_subdirectory(calibrate) # the calibration firmware (two-image flow on an Uno)
