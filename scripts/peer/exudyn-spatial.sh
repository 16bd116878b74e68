#!/usr/bin/env bash
# The spatial peer measurement of issue 14 (part 6), run by hand (CI does not depend on
# Exudyn):
#   scripts/peer/exudyn-spatial.sh
# makes the venv target/peer-venv (exudyn 1.13.6, numpy; shared with exudyn.sh), writes the
# spatial cases with their exact answers (target/peer/spatial-cases.json) with our example,
# solves them with Exudyn's ObjectBeamGeometricallyExact and writes
# target/peer/exudyn-spatial.json. Then:
#   cargo run --release -p ancf-suite --example spatial_peer -- --peer target/peer/exudyn-spatial.json
# Extra arguments go to exudyn_spatial.py (--penalty F: EA = GA = F EI/l²; --load-steps N; --only abcd: those groups).
set -euo pipefail
cd "$(dirname "$0")/../.."
venv=target/peer-venv
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
fi
"$venv/bin/pip" install --quiet exudyn==1.13.6 numpy
"$venv/bin/python" -c "import exudyn; assert exudyn.__version__ == '1.13.6', exudyn.__version__"
mkdir -p target/peer
cargo run --quiet --release -p ancf-suite --example spatial_peer -- --write-cases target/peer/spatial-cases.json
"$venv/bin/python" -W ignore::DeprecationWarning scripts/peer/exudyn_spatial.py \
    target/peer/spatial-cases.json target/peer/exudyn-spatial.json "$@"
echo "wrote target/peer/exudyn-spatial.json" >&2
