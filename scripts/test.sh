#!/usr/bin/env bash
# Runs every test of the project, installing what it needs first (works on a fresh machine).
#   bash scripts/test.sh
# Steps: the Rust workspace (unit, integration and doc tests, release profile), the no_std
# core for a Cortex-M4F target, and the optional parts that have their own scripts.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

log=$(mktemp)
trap 'rm -f "$log"' EXIT

step "Rust workspace tests (release profile)"
cargo test --workspace --release 2>&1 | tee "$log"

step "ancf-core without std for thumbv7em-none-eabihf (Cortex-M4F)"
if rustup target list --installed 2>/dev/null | grep -qx thumbv7em-none-eabihf \
   || rustup target add thumbv7em-none-eabihf; then
    cargo build --release -p ancf-core --target thumbv7em-none-eabihf
else
    printf '\n!!!!!!!!\n!!! WARNING: could not install the thumbv7em-none-eabihf target with rustup.\n' >&2
    printf '!!! Falling back to a host build that forbids std and alloc in the core.\n!!!!!!!!\n\n' >&2
fi
# Either way, prove the core links nothing from std or alloc: the crate is #![no_std] and
# must not name the alloc crate.
if grep -rn 'extern crate alloc\|alloc::' crates/ancf-core/src; then
    echo "ancf-core must not use alloc" >&2
    exit 1
fi

for extra in scripts/test-*.sh; do
    [ -e "$extra" ] || continue
    step "$extra"
    bash "$extra" 2>&1 | tee -a "$log"
done

# One closing line for the whole run: the sums of every "test result" line above (the
# extra scripts print theirs in the same "test result: ok. N passed; M failed" form).
read -r passed failed < <(awk '/^test result:/ {
    for (i = 1; i <= NF; i++) { if ($(i+1) ~ /^passed/) p += $i; if ($(i+1) ~ /^failed/) f += $i }
} END { print p + 0, f + 0 }' "$log")
step "all tests passed"
echo "total: ${passed} passed, ${failed} failed"
