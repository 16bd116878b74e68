#!/usr/bin/env bash
# Runs the ancf-core solver in f32 on an emulated Cortex-M4F and checks it against f64.
#   bash scripts/test-embedded.sh
#
# Builds embedded/qemu-m4f (its own Cargo package and workspace, target dir
# embedded/qemu-m4f/target) for thumbv7em-none-eabihf and runs it under QEMU's mps2-an386
# machine with semihosting: the planar paper robot and the spatial two-section,
# three-chamber arm, forward and inverse. The binary compares every f32 result with the f64
# solution that its build script computed on the host with the same ancf-core, prints one
# line per check and exits non-zero if any failed. Installs what it needs on a fresh
# machine (the rustup target; qemu-system-arm through apt). Without apt the binary is still
# built, but not run.
#
# Ends with one line in the form of cargo's test summaries, so scripts/test.sh counts the
# checks: "test result: ok. N passed; 0 failed; ..." (the build is one of the N).
set -uo pipefail
cd "$(dirname "$0")/.."

TARGET=thumbv7em-none-eabihf
PKG_DIR=embedded/qemu-m4f
ELF="$PKG_DIR/target/$TARGET/release/ancf-qemu-m4f"
start=$(date +%s)
passed=0
failed=0
ignored=0

step() { printf '\n==> %s\n' "$*"; }
loud() {
    printf '\n!!!!!!!!\n' >&2
    printf '!!! WARNING: %s\n' "$@" >&2
    printf '!!!!!!!!\n\n' >&2
}
summary() {
    local secs=$(($(date +%s) - start))
    local verdict=ok
    [ "$failed" -eq 0 ] || verdict=FAILED
    echo "test result: ${verdict}. ${passed} passed; ${failed} failed; ${ignored} ignored; 0 measured; 0 filtered out; finished in ${secs}s"
    [ "$failed" -eq 0 ]
    exit $?
}
as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@"; else return 1; fi
}

step "Rust target $TARGET"
if ! rustup target list --installed 2>/dev/null | grep -qx "$TARGET"; then
    rustup target add "$TARGET" || loud "could not install the $TARGET target with rustup"
fi

step "QEMU (qemu-system-arm)"
run_qemu=yes
if ! command -v qemu-system-arm >/dev/null; then
    if command -v apt-get >/dev/null \
        && as_root apt-get update -qq \
        && as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq qemu-system-arm; then
        :
    else
        run_qemu=no
        loud "qemu-system-arm is missing and could not be installed with apt-get." \
             "The Cortex-M4F binary is built but NOT run: its checks are skipped."
    fi
fi
command -v qemu-system-arm >/dev/null && qemu-system-arm --version | head -n 1

step "Build $PKG_DIR for $TARGET (release)"
# cargo reads embedded/qemu-m4f/.cargo/config.toml (target, linker script, runner) only
# when run from that directory.
if (cd "$PKG_DIR" && cargo build --release); then
    passed=$((passed + 1))
    echo "build ok"
    if command -v size >/dev/null; then size "$ELF"; fi
else
    failed=$((failed + 1))
    echo "build FAILED"
    summary
fi

if [ "$run_qemu" = no ]; then
    ignored=$((ignored + 1))
    summary
fi

step "Run on QEMU mps2-an386 (Cortex-M4F), semihosting, -icount shift=0"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
# -icount shift=0: one instruction per ns of virtual time, so SysTick counts instructions
# (QEMU is not cycle-accurate). stdin from /dev/null: nothing to type, no tty mode changes.
timeout 120 qemu-system-arm -M mps2-an386 -nographic \
    -semihosting-config enable=on,target=native -icount shift=0 \
    -kernel "$ELF" </dev/null 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}

line=$(grep -E '^checks: [0-9]+ passed; [0-9]+ failed; [0-9]+ ignored' "$log" | tail -n 1)
if [ -n "$line" ]; then
    read -r p f i < <(echo "$line" | sed -E 's/^checks: ([0-9]+) passed; ([0-9]+) failed; ([0-9]+) ignored.*/\1 \2 \3/')
    passed=$((passed + p))
    failed=$((failed + f))
    ignored=$((ignored + i))
fi
if [ "$rc" -ne 0 ]; then
    if [ "$rc" -eq 124 ]; then
        echo "the Cortex-M4F binary timed out after 120 s"
    else
        echo "the Cortex-M4F binary exited with status $rc"
    fi
    # A crash or a hang before the summary is one more failure (a non-zero exit after a
    # summary with failures is already counted there).
    if [ -z "$line" ] || [ "${f:-0}" -eq 0 ]; then failed=$((failed + 1)); fi
elif [ -z "$line" ]; then
    echo "the Cortex-M4F binary printed no summary"
    failed=$((failed + 1))
fi
summary
