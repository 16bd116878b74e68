#!/usr/bin/env bash
# The Python module's tests: builds the wheel with maturin into a virtual environment and
# runs pytest on it (crates/ancf-py/tests), comparing with the `ancf` CLI. Installs everything
# it needs from PyPI on a fresh machine. Run by scripts/test.sh; alone:
#   bash scripts/test-python.sh            # BENCH=1 also prints the overhead benchmark
# Ends with a "test result: ok. N passed; M failed; ..." line (or FAILED.) for the totals.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)

python=${PYTHON:-python3}
venv=target/py-venv
wheels=target/wheels/ancf-py
# Pinned so that a fresh machine builds and tests exactly what was checked here.
pins=(maturin==1.16.0 numpy==2.4.6 pytest==9.2.0)

step() { printf '\n--> %s\n' "$*"; }

step "virtual environment $venv ($("$python" --version 2>&1))"
# Reused when it was made by the same interpreter (pip skips what is installed already).
want=$("$python" -c 'import sys; print(sys.version)')
if [ -x "$venv/bin/python" ] && [ "$("$venv/bin/python" -c 'import sys; print(sys.version)' 2>/dev/null)" = "$want" ]; then
    echo "reusing $venv"
else
    rm -rf "$venv"
    "$python" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "${pins[@]}"

step "the ancf binary (for the CLI agreement tests)"
cargo build --release --quiet -p ancf-cli --bin ancf

step "the wheel (maturin build --release)"
rm -rf "$wheels"
"$venv/bin/maturin" build --release --quiet -m crates/ancf-py/Cargo.toml \
    --interpreter "$venv/bin/python" --out "$wheels"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps \
    --force-reinstall "$wheels"/ancf-*.whl

# The Python rig client against the real firmware in simavr (firmware/sim/test_rig_firmware.py)
# needs the simulator and the Nano build that scripts/test-firmware.sh leaves in target/firmware
# (scripts/test.sh runs it before this script); without them it is skipped, loudly.
sim=$root/target/firmware/nano_sim
elf=$root/target/firmware/nano/ancf_regulator_.elf
firmware_tests=()
loud() { printf '\n!!!!!!!!\n!!! WARNING: %s\n!!!!!!!!\n\n' "$*" >&2; }
stamp=$root/target/firmware/sim-sources.sha256
if [ -x "$sim" ] && [ -f "$elf" ] && [ -f "$stamp" ]; then
    if ! sha256sum --check --status "$stamp"; then
        loud "the firmware or simulator sources changed since scripts/test-firmware.sh built $elf: the Python rig client was NOT run against the firmware (run scripts/test-firmware.sh first)"
    else
        firmware_tests=("$root/firmware/sim/test_rig_firmware.py")
        export ANCF_NANO_SIM=$sim ANCF_NANO_ELF=$elf
    fi
else
    loud "no simavr harness in target/firmware (scripts/test-firmware.sh builds it when simavr is installed): the Python rig client was NOT run against the firmware"
fi

step "pytest crates/ancf-py/tests ${firmware_tests[*]:+and firmware/sim/test_rig_firmware.py}"
junit=$(mktemp --suffix=.xml)
trap 'rm -f "$junit"' EXIT
status=0
# Run from outside the source tree so that `import ancf` is the installed wheel.
(cd /tmp && ANCF_BIN="$root/target/release/ancf" ANCF_REQUIRE_CLI=1 \
    "$root/$venv/bin/python" -m pytest -q -p no:cacheprovider "$root/crates/ancf-py/tests" \
    "${firmware_tests[@]}" --junitxml="$junit") || status=$?

if [ "${BENCH:-0}" = 1 ]; then
    step "overhead benchmark"
    (cd /tmp && "$root/$venv/bin/python" "$root/crates/ancf-py/bench/overhead.py")
fi

# One cargo-style line from pytest's JUnit report, so the project's totals include pytest's.
read -r tests failures errors skipped < <("$venv/bin/python" - "$junit" <<'EOF'
import sys
import xml.etree.ElementTree as ET
try:
    root = ET.parse(sys.argv[1]).getroot()
    suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
    print(*(sum(int(s.get(k, 0)) for s in suites) for k in ("tests", "failures", "errors", "skipped")))
except Exception:
    print(0, 0, 1, 0)
EOF
)
failed=$((failures + errors))
passed=$((tests - failed - skipped))
if [ "$status" -eq 0 ] && [ "$failed" -eq 0 ] && [ "$tests" -gt 0 ]; then
    echo "test result: ok. ${passed} passed; ${failed} failed; ${skipped} ignored; 0 measured; 0 filtered out"
else
    [ "$failed" -gt 0 ] || failed=1
    echo "test result: FAILED. ${passed} passed; ${failed} failed; ${skipped} ignored; 0 measured; 0 filtered out"
    exit 1
fi
