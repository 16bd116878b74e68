#!/usr/bin/env bash
# Latency of `ancf follow`: target in -> pressures handed to the rig client (`solve_us`:
# parse and warm solve, host time; the serial write and acknowledgement are `send_us`),
# medians over the rows of every shipped trajectory streamed three times to the mock board,
# five runs each. Prints a Markdown table.
#   bash scripts/bench-follow.sh
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet -p ancf-cli --bin ancf
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "| stream | targets | median solve_us | p90 solve_us | median send_us (mock serial) |"
echo "|---|---|---|---|---|"
for name in S J T U circle; do
    f=$tmp/$name.csv
    { echo x_m,y_m; for _ in 1 2 3; do grep -v '^#' "examples/trajectories/$name.csv" | tail -n +2; done; } > "$f"
    for run in 1 2 3 4 5; do
        target/release/ancf follow --mock "$f" 2>/dev/null | tail -n +3   # drop the header and the cold first row
    done > "$tmp/$name.rows"
    python3 - "$tmp/$name.rows" "$name" <<'PY'
import statistics, sys
rows = [l.split(",") for l in open(sys.argv[1]) if l.strip()]
solve = sorted(float(r[-2]) for r in rows)
send = sorted(float(r[-1]) for r in rows)
p90 = solve[int(0.9 * (len(solve) - 1))]
print(f"| {sys.argv[2]} ×3 | {len(rows) // 5 + 1} | {statistics.median(solve):.1f} µs | {p90:.1f} µs | {statistics.median(send):.0f} µs |")
PY
done
