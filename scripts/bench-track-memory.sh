#!/usr/bin/env bash
# Peak memory and wall time of `ancf track` on a generated 1 M-row trajectory (issue 10:
# under 100 MB and no slower than ≈15 s). Usage: bash scripts/bench-track-memory.sh [ROWS]
# Needs GNU time (/usr/bin/time -v); builds the release binary first. ALL=1 also measures
# `track --svg` and `replay` (see the end).
set -euo pipefail
cd "$(dirname "$0")/.."
rows="${1:-1000000}"
cargo build --release -p ancf-cli --quiet
dir="$(mktemp -d)"
trap 'rm -rf "$dir"' EXIT
# Twenty laps of a 20 mm circle inside the hanging robot's workspace.
awk -v n="$rows" 'BEGIN {
  print "x_m,y_m";
  for (i = 0; i < n; i++) {
    a = i * 2 * 3.141592653589793 / n * 20;
    printf "%.6f,%.6f\n", 0.08 + 0.02 * cos(a), -0.26 + 0.02 * sin(a);
  }
}' > "$dir/trajectory.csv"
/usr/bin/time -v target/release/ancf track "$dir/trajectory.csv" -o "$dir/pressures.csv" \
  > "$dir/summary.txt" 2> "$dir/time.txt"
cat "$dir/summary.txt"
rss_kb="$(awk -F': ' '/Maximum resident set size/ {print $2}' "$dir/time.txt")"
wall="$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$dir/time.txt")"
echo "rows $rows: peak RSS $((rss_kb / 1024)) MB, wall $wall"
# ALL=1: also `track --svg` (the predicted path replayed as it streams) and `replay` of the
# pressure file just written (checked row by row, then replayed row by row).
if [ "${ALL:-0}" = 1 ]; then
  measure() {
    local name="$1"; shift
    /usr/bin/time -v "$@" > /dev/null 2> "$dir/time.txt"
    rss_kb="$(awk -F': ' '/Maximum resident set size/ {print $2}' "$dir/time.txt")"
    wall="$(awk -F': ' '/Elapsed \(wall clock\)/ {print $2}' "$dir/time.txt")"
    echo "$name, rows $rows: peak RSS $((rss_kb / 1024)) MB, wall $wall"
  }
  measure "track --svg" target/release/ancf track "$dir/trajectory.csv" -o "$dir/p2.csv" \
    --svg "$dir/t.svg" --quiet
  measure "replay" target/release/ancf replay "$dir/pressures.csv" -o "$dir/r.csv" --quiet
fi
