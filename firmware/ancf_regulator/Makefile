# Builds the sketch headlessly with Debian's arduino-mk (apt-get install arduino-mk gcc-avr
# avr-libc):   make            build      make upload MONITOR_PORT=/dev/ttyUSB0   flash
# scripts/test-firmware.sh builds it into target/ with OBJDIR=... and reports flash and RAM.
BOARD_TAG     = nano
# The current Nano bootloader (optiboot, 115200 Bd uploads). Boards from before 2018 and
# most clones have the old one: make BOARD_SUB=atmega328old.
BOARD_SUB    ?= atmega328
ARDUINO_DIR   = /usr/share/arduino
ARDMK_DIR     = /usr/share/arduino
AVR_TOOLS_DIR = /usr
MONITOR_PORT ?= /dev/ttyUSB0
OBJDIR       ?= build-$(BOARD_TAG)-$(BOARD_SUB)
# Debian's avr-libc lacks DECIMAL_DIG, which the Arduino core's Print.cpp wants.
CXXFLAGS     += -DDECIMAL_DIG=__DECIMAL_DIG__ -Wall -Wextra
CXXFLAGS_STD  = -std=gnu++11

include /usr/share/arduino/Arduino.mk
