#!/usr/bin/env bash
# The peer measurement of issue 11, run by hand (CI does not depend on Exudyn):
#   scripts/peer/exudyn.sh
# makes the venv target/peer-venv (exudyn 1.13.6, numpy), writes the study's cases
# (target/peer/cases.json) with our example, solves them with Exudyn's ANCFCable2D and
# writes target/peer/exudyn.json. Then:
#   cargo run --release -p ancf-suite --example formulations -- --peer target/peer/exudyn.json
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/peer-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet exudyn==1.13.6 numpy
"$venv/bin/python" -c "import exudyn; assert exudyn.__version__ == '1.13.6', exudyn.__version__"
mkdir -p target/peer
cargo run --quiet --release -p ancf-suite --example formulations -- --write-cases target/peer/cases.json
"$venv/bin/python" -W ignore::DeprecationWarning scripts/peer/exudyn_cases.py \
    target/peer/cases.json target/peer/exudyn.json "$@"
echo "wrote target/peer/exudyn.json" >&2
