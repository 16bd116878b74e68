#!/usr/bin/env bash
# Firmware checks (called by scripts/test.sh; runs alone too: bash scripts/test-firmware.sh).
#
# 1. The firmware's protocol and device code (firmware/ancf_regulator/ancf_{protocol,device}.cpp),
#    compiled with the host's g++ (with sanitizers where available), against
#    docs/protocol-vectors.txt: the same bytes the Rust codec and device model are checked
#    against (crates/ancf-hw/tests/vectors.rs). Always runs: g++ is always there.
# 2. The vector file is what its generator writes (crates/ancf-hw/tools/make_vectors.py), and
#    the Rust codec and device model build without std (for thumbv7em-none-eabihf if installed).
# 3. The sketch built headlessly for the Arduino Nano (ATmega328P) with Debian's arduino-mk;
#    flash and RAM use reported and checked against the chip.
# 4. With simavr: the real firmware on a simulated ATmega328P, its UART on a pseudo-terminal,
#    driven by the real `ancf` binary: handshake, set and hold, a streamed track file, and a
#    host killed mid-session (the board's link watchdog must vent within its time).
# 5. The Python rig client (ancf.Rig) against the same simulated firmware:
#    firmware/sim/test_rig_firmware.py, run by scripts/test-python.sh (it needs the wheel,
#    which that script builds; scripts/test.sh runs this script first) with the simulator and
#    the ELF this script leaves in target/firmware, if their sources have not changed since
#    (target/firmware/sim-sources.sha256).
#
# Installs gcc-avr, avr-libc, arduino-mk, libsimavr-dev and libelf-dev with apt when they are
# missing (as root, DEBIAN_FRONTEND=noninteractive); says so loudly when it cannot, and still
# runs step 1.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
OUT=$ROOT/target/firmware
mkdir -p "$OUT"

passed=0
failed=0
ok() { echo "ok: $*"; passed=$((passed + 1)); }
bad() { echo "FAIL: $*" >&2; failed=$((failed + 1)); }
loud() { printf '\n!!!!!!!!\n!!! WARNING: %s\n!!!!!!!!\n\n' "$*" >&2; }

# ---- tools --------------------------------------------------------------------------------
missing=()
command -v avr-gcc > /dev/null || missing+=(gcc-avr)
[ -f /usr/lib/avr/include/avr/io.h ] || missing+=(avr-libc)
[ -f /usr/share/arduino/Arduino.mk ] || missing+=(arduino-mk)
[ -f /usr/include/simavr/sim_avr.h ] || missing+=(libsimavr-dev)
[ -f /usr/include/libelf.h ] || [ -f /usr/include/libelf/libelf.h ] || missing+=(libelf-dev)
if [ ${#missing[@]} -gt 0 ]; then
    echo "installing: ${missing[*]}"
    if command -v apt-get > /dev/null && [ "$(id -u)" = 0 ]; then
        export DEBIAN_FRONTEND=noninteractive
        if ! { apt-get update -q && apt-get install -y -q --no-install-recommends "${missing[@]}"; } > "$OUT/apt.log" 2>&1; then
            tail -5 "$OUT/apt.log" >&2
            loud "apt-get could not install ${missing[*]} (see $OUT/apt.log): the AVR build and the simulation are skipped"
        fi
    else
        loud "no apt-get as root here: cannot install ${missing[*]}; the AVR build and the simulation are skipped"
    fi
fi

# ---- 1. host test of the firmware's code against the shared vectors -----------------------
SRC=firmware/ancf_regulator
CXX=${CXX:-g++}
san="-fsanitize=address,undefined -fno-sanitize-recover=all"
echo 'int main(){}' > "$OUT/probe.cpp"
$CXX $san "$OUT/probe.cpp" -o "$OUT/probe" 2> /dev/null || san=""
$CXX -std=c++11 -O1 -g -Wall -Wextra -Werror $san -I "$SRC" \
    firmware/test/host_test.cpp "$SRC/ancf_protocol.cpp" "$SRC/ancf_device.cpp" -o "$OUT/host_test"
if "$OUT/host_test" docs/protocol-vectors.txt; then
    ok "firmware protocol and device code match docs/protocol-vectors.txt (host ${CXX}${san:+, sanitizers})"
else
    bad "firmware code against docs/protocol-vectors.txt"
fi

# ---- 2. the vectors are what the generator writes -------------------------------------------
if command -v python3 > /dev/null; then
    if python3 crates/ancf-hw/tools/make_vectors.py --check; then
        ok "docs/protocol-vectors.txt is up to date"
    else
        bad "docs/protocol-vectors.txt differs from crates/ancf-hw/tools/make_vectors.py"
    fi
fi

# ---- 2b. the Rust codec and device model without std (what a microcontroller would run) -----
if rustup target list --installed 2> /dev/null | grep -qx thumbv7em-none-eabihf; then
    nostd=(--target thumbv7em-none-eabihf)
else
    nostd=()
fi
if cargo build --release -q -p ancf-hw --no-default-features "${nostd[@]}"; then
    ok "ancf-hw codec and device model build without std ${nostd[*]:-(host)}"
else
    bad "ancf-hw without std"
fi

# ---- 3. the sketch for the Nano --------------------------------------------------------------
ELF=$OUT/nano/ancf_regulator_.elf
# What scripts/test-python.sh checks before it runs the Python rig client against this build:
# the hashes of the sources the ELF and the simulator were built from (written in step 4).
STAMP=$OUT/sim-sources.sha256
rm -f "$STAMP"
built=""
if [ -f /usr/share/arduino/Arduino.mk ] && command -v avr-gcc > /dev/null; then
    rm -rf "$OUT/nano"
    if make -C "$SRC" OBJDIR="$OUT/nano" > "$OUT/build.log" 2>&1; then
        # Our sources must build without a warning (the Arduino core has its own).
        if grep -E "ancf_[a-z_]+\.(cpp|h|ino)[:0-9]*: warning" "$OUT/build.log" >&2; then
            bad "the sketch builds with warnings"
        fi
        size=$(avr-size -A "$ELF")
        flash=$(awk '$1 == ".text" || $1 == ".data" { s += $2 } END { print s }' <<< "$size")
        ram=$(awk '$1 == ".data" || $1 == ".bss" || $1 == ".noinit" { s += $2 } END { print s }' <<< "$size")
        echo "Arduino Nano (ATmega328P, optiboot): flash $flash of 30720 bytes ($((100 * flash / 30720)) %), RAM $ram of 2048 bytes ($((100 * ram / 2048)) %) before the stack"
        if [ "$flash" -le 30720 ] && [ "$ram" -le 1536 ]; then
            ok "sketch built with arduino-mk for the Nano"
            built=1
        else
            bad "the sketch does not fit the Nano (flash $flash, RAM $ram)"
        fi
    else
        tail -20 "$OUT/build.log" >&2
        bad "arduino-mk build of the sketch (log: $OUT/build.log)"
    fi
else
    loud "arduino-mk or gcc-avr missing: the sketch was NOT built for the Nano"
fi

# ---- 4. the real firmware in simavr, driven by the ancf binary through a pty ------------------
if [ -n "$built" ] && [ -f /usr/include/simavr/sim_avr.h ] \
    && gcc -O2 -Wall -I/usr/include/simavr firmware/sim/nano_sim.c -o "$OUT/nano_sim" \
        -lsimavr -lsimavrparts -lelf -lpthread -lutil 2> "$OUT/sim-build.log"; then
    sha256sum firmware/ancf_regulator/* firmware/sim/nano_sim.c > "$STAMP"
    cargo build --release -q -p ancf-cli --bin ancf
    ANCF=$ROOT/target/release/ancf
    LOG=$OUT/sim.log
    "$OUT/nano_sim" "$ELF" 60 > "$LOG" 2>&1 &
    sim=$!
    holder=""
    cleanup() {
        [ -n "$holder" ] && kill -9 "$holder" 2> /dev/null || true
        kill "$sim" 2> /dev/null || true
    }
    trap cleanup EXIT
    for _ in $(seq 100); do grep -q '^pty ' "$LOG" && break; sleep 0.05; done
    pty=$(awk '$1 == "pty" { print $2; exit }' "$LOG")
    # Generous reply timeout: the simulation may run slower than real time on a busy machine.
    link=(--port "$pty" --boot-wait-ms 0 --reply-timeout-ms 500)
    sim_ms() { awk '$1 == "t" { t = $2 } END { print t + 0 }' "$LOG"; }
    # Setpoint counts on D9/D10 for a pressure, with the default calibration of ancf_config.h
    # (ITV1050, 900 kPa at 5 V, unity drive): round(kPa / 900 * 4096).
    counts() { awk -v p="$1" 'BEGIN { printf "%d", p / 900 * 4096 + 0.5 }'; }

    if [ -n "$pty" ] && out=$("$ANCF" device "${link[@]}" status) \
        && grep -q "firmware 1.0.0" <<< "$out" && grep -q "limit 200.0 kPa, watchdog 500 ms" <<< "$out"; then
        ok "simavr: handshake and status from the real firmware on $pty"
    else
        bad "simavr: status (${out:-no output})"
    fi

    if "$ANCF" device "${link[@]}" set --pressures-kpa=150,-100 --hold-s 1 > /dev/null 2>&1 \
        && grep -q "^out [0-9]* $(counts 150) $(counts 100) 9$" "$LOG"; then
        ok "simavr: 150/-100 kPa held through chamber 1 / chamber 2 valves as $(counts 150)/$(counts 100) PWM counts, then vented"
    else
        bad "simavr: set and hold (outputs: $(grep '^out' "$LOG" | tail -3 | tr '\n' ' '))"
    fi

    "$ANCF" track examples/trajectories/J.csv -o "$OUT/J-pressures.csv" > /dev/null 2>&1
    if out=$("$ANCF" send "${link[@]}" "$OUT/J-pressures.csv" --rate-hz 20) && grep -q "every setpoint acknowledged" <<< "$out"; then
        ok "simavr: $out"
    else
        bad "simavr: send ($out)"
    fi

    # The host dies mid-session (kill -9: no vent): the board's link watchdog must vent.
    "$ANCF" device "${link[@]}" set --pressures-kpa=120,0 > /dev/null 2>&1 &
    holder=$!
    c120=$(counts 120)
    for _ in $(seq 100); do grep -q "^out [0-9]* $c120 0 1$" "$LOG" && break; sleep 0.05; done
    sleep 0.7
    { kill -9 "$holder" && wait "$holder"; } 2> /dev/null || true
    holder=""
    killed_at=$(sim_ms)
    sleep 1.5
    vented_at=$(awk -v k="$killed_at" '$1 == "out" && $2 >= k - 150 && $3 == 0 && $4 == 0 { print $2; exit }' "$LOG")
    out=$("$ANCF" device "${link[@]}" status 2>&1 || true)
    # Within the 500 ms watchdog of the last heartbeat (sent every 125 ms), with 100 ms of
    # granularity in the log's clock.
    if [ -n "$vented_at" ] && [ $((vented_at - killed_at)) -le 750 ] \
        && grep -q "faults before this session: watchdog-vented" <<< "$out" \
        && grep -q "1 watchdog trips" <<< "$out"; then
        ok "simavr: host killed at ~${killed_at} ms, the firmware's watchdog vented at ${vented_at} ms and reported it"
    else
        bad "simavr: watchdog after a killed host (killed ~${killed_at} ms, vented ${vented_at:-never}; $out)"
    fi
    cleanup
    trap - EXIT
else
    loud "simavr (libsimavr-dev) or the Nano build missing: the firmware was NOT run end to end"
fi

echo "firmware: $passed passed, $failed failed"
# In cargo's form too, so that scripts/test.sh's closing total counts these checks.
if [ "$failed" = 0 ]; then
    echo "test result: ok. $passed passed; 0 failed; 0 ignored; 0 measured; 0 filtered out"
else
    echo "test result: FAILED. $passed passed; $failed failed; 0 ignored; 0 measured; 0 filtered out"
fi
[ "$failed" = 0 ]
