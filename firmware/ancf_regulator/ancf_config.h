// Everything a user sets for their rig: limits, timings, pins, and the calibration of the
// setpoint outputs for the SMC ITV1050 regulators. See firmware/README.md for the wiring and
// the calibration procedure.
#ifndef ANCF_CONFIG_H
#define ANCF_CONFIG_H

// ---- Version (reported by HELLO) -------------------------------------------------------
#define ANCF_FW_MAJOR 1
#define ANCF_FW_MINOR 0
#define ANCF_FW_PATCH 0

// ---- Link ------------------------------------------------------------------------------
// The host's --baud must match. 115200 works with every USB adapter; 250000, 500000 and
// 1000000 are exact divisions of the Nano's 16 MHz and also work with FTDI/CH340 chips.
#define ANCF_BAUD 115200
// Vent everything when no valid frame arrives for this long (HELLO may ask for 50..5000 ms).
#define ANCF_WATCHDOG_MS 500
// The MCU's hardware watchdog (250 ms) resets the board if the firmware ever hangs; it then
// boots vented. Needs the current Nano bootloader (optiboot): the old one (ATmegaBOOT, "Old
// Bootloader" boards) cannot handle a watchdog reset and reboots forever; set 0 only there.
#define ANCF_MCU_WATCHDOG 1

// ---- Safety limits and timings ---------------------------------------------------------
// The board's own limit, kPa: it clamps every setpoint to this whatever the host sends. Set it
// to the robot's (paper: 200 kPa) or lower, never above what the chambers stand.
#define ANCF_MAX_KPA 200
// A chamber exhausts through its zeroed regulator for this long before its valve closes.
// Long enough to empty the chamber and tubing from ANCF_MAX_KPA (measure it on the rig).
#define ANCF_VENT_MS 250
// Both valves of a section closed this long before the other opens (relay release plus
// valve closing time, with margin: break before make).
#define ANCF_DEADTIME_MS 30
// A valve is given this long to open, at setpoint 0, before the setpoint is applied.
#define ANCF_SETTLE_MS 30

// ---- Pins (Arduino Nano) ---------------------------------------------------------------
// Setpoints: Timer1's two PWM outputs, OC1A = D9 (section 1) and OC1B = D10 (section 2),
// each through an RC low-pass filter and a buffer (see README) to an ITV1050's input.
// Valves: one relay per valve; relay k of section s is the valve of chamber k.
#define ANCF_PIN_S1_CHAMBER1 4
#define ANCF_PIN_S1_CHAMBER2 5
#define ANCF_PIN_S2_CHAMBER1 6
#define ANCF_PIN_S2_CHAMBER2 7
// Most relay modules (optocoupled, with a transistor) energise on a LOW input: 1. Set 0 for
// relays driven by an active-high transistor or MOSFET stage.
#define ANCF_RELAY_ACTIVE_LOW 1
// On while a host session is armed.
#define ANCF_PIN_LED 13

// ---- Setpoint calibration (SMC ITV1050) ------------------------------------------------
// The regulator's output at full input signal: ITV1050 (set pressure 0.005-0.9 MPa): 900.
// (ITV1030: 500, ITV1010: 100.)
#define ANCF_ITV_FULL_SCALE_KPA 900.0
// The input signal that gives full scale: 5.0 for the 0-5 V models (ITV10x0-x2...), 10.0
// for the 0-10 V ones (ITV10x0-x3...).
#define ANCF_ITV_INPUT_FULL_SCALE_V 5.0
// Volts at the ITV input per volt of filtered PWM: 1.0 for a unity-gain buffer after the
// filter; 2.0 with a x2 non-inverting stage (needed to reach a 0-10 V input's upper range
// from a 5 V pin; at 200 kPa a 0-10 V ITV1050 needs only 2.22 V, so 1.0 also works there).
#define ANCF_DRIVE_GAIN 1.0
// The PWM's high level: the Nano's 5 V rail as measured under load (4.6-5.1 V on USB power;
// use a regulated 5 V supply for repeatable pressures).
#define ANCF_VCC_V 5.0
// Per-section trim from a two-point calibration against a reference gauge (README): the
// commanded pressure c is sent to the regulator as c * GAIN + OFFSET.
#define ANCF_TRIM_GAIN_1 1.0
#define ANCF_TRIM_OFFSET_KPA_1 0.0
#define ANCF_TRIM_GAIN_2 1.0
#define ANCF_TRIM_OFFSET_KPA_2 0.0

#endif
