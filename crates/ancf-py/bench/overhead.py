"""Overhead of the Python layer over the Rust solves, and the time of a 38-point track batch.

    python crates/ancf-py/bench/overhead.py [--repeat R]

Per-call overhead = (time of the Python call) − (time of the Rust solve inside it, which the
result reports as `solve_time_s`, measured in Rust around the solver call only), per call;
the medians are printed. Batch times are medians of whole `track` calls, seen from Python.
"""

import argparse
import pathlib
import statistics
import time

import numpy as np

import ancf

REPO = pathlib.Path(__file__).resolve().parents[3]


def per_call(fn, n):
    """Medians over n calls: wall time of the call, its Rust solve time, and the difference."""
    calls, solves, over = [], [], []
    clock = time.perf_counter_ns
    for _ in range(n):
        t0 = clock()
        r = fn()
        t1 = clock()
        call = (t1 - t0) * 1e-9
        calls.append(call)
        solves.append(r.solve_time_s)
        over.append(call - r.solve_time_s)
    return statistics.median(calls), statistics.median(solves), statistics.median(over)


def batch(fn, n, setup=None):
    times, rust = [], []
    for _ in range(n):
        if setup is not None:
            setup()
        t0 = time.perf_counter()
        r = fn()
        times.append(time.perf_counter() - t0)
        rust.append(r.solve_time_s)
    return statistics.median(times), statistics.median(rust)


def us(s):
    return f"{s * 1e6:8.2f} µs"


def ms(s):
    return f"{s * 1e3:8.3f} ms"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3000, help="calls per per-call figure")
    args = ap.parse_args()
    n = args.repeat
    robot = ancf.Robot.paper()

    print(f"ancf {ancf.__version__}, paper robot ({robot.node_count} nodes); medians of {n} calls")
    print(f"{'call':58} {'call':>11} {'Rust solve':>11} {'overhead':>11}")

    def row(label, fn, calls=n):
        for _ in range(50):  # warm caches
            fn()
        c, s, o = per_call(fn, calls)
        print(f"{label:58} {us(c)} {us(s)} {us(o)}")
        return o

    worst = 0.0
    for p, m in [([100.0, -50.0], 0.03), ([-150.0, 100.0], 0.0), ([200.0, 200.0], 0.06)]:
        worst = max(worst, row(f"forward(pressures_kpa={p}, payload_kg={m})",
                               lambda p=p, m=m: robot.forward(pressures_kpa=p, payload_kg=m)))
    p_arr = np.array([100.0, -50.0])
    worst = max(worst, row("  same, pressures as a float64 array",
                           lambda: robot.forward(pressures_kpa=p_arr, payload_kg=0.03)))
    worst = max(worst, row("  same, then read tip_m and nodes",
                           lambda: _touch(robot.forward(pressures_kpa=p_arr, payload_kg=0.03))))
    start = robot.forward(pressures_kpa=[100.0, -50.0], payload_kg=0.03)
    worst = max(worst, row("forward warm (start=, 1 kPa step)",
                           lambda: robot.forward(pressures_kpa=[101.0, -50.0], payload_kg=0.03, start=start)))
    inv0 = robot.inverse([0.08, -0.27], payload_kg=0.03)
    worst = max(worst, row("inverse warm (start=, 1 mm step)",
                           lambda: robot.inverse([0.081, -0.27], payload_kg=0.03, start=inv0)))
    row("inverse cold (atlas cached; 8 seeds)",
        lambda: robot.inverse([0.05, -0.28], payload_kg=0.03), calls=max(50, n // 30))
    print(f"largest median per-call overhead: {worst * 1e6:.2f} µs (target ≤ 2 µs)")

    # 38 distinct points of a closed 2 cm circle: lap after lap, every point (the first of
    # each lap too) is solved from the previous one: a warm-started batch.
    a = 2 * np.pi * np.arange(38) / 38
    circle = np.c_[0.08 + 0.02 * np.cos(a), -0.27 + 0.02 * np.sin(a)]
    reps = max(50, n // 20)
    print(f"\n38-point track batches, 2 cm circle, 30 g; medians of {reps} batches")
    print(f"{'batch':58} {'Python':>11} {'Rust':>11}")
    tracker = robot.tracker()
    tracker.track(circle, 0.03)  # positioned at the end of a lap
    t, r = batch(lambda: tracker.track(circle, 0.03), reps)
    print(f"{'Tracker.track, warm-started (continuing laps)':58} {ms(t)} {ms(r)}")
    warm = t
    t, r = batch(lambda: robot.track(circle, 0.03), reps)
    print(f"{'Robot.track, first point cold (atlas cached)':58} {ms(t)} {ms(r)}")
    t, r = batch(lambda: ancf.Robot.paper().track(circle, 0.03), max(10, reps // 5))
    print(f"{'Robot.track on a new robot (atlas built: 81 forward solves)':58} {ms(t)} {ms(r)}")
    s_csv = REPO / "examples" / "trajectories" / "S.csv"
    if s_csv.exists():
        s_pts = _read_xy(s_csv)
        t, r = batch(lambda: robot.track(s_pts, 0.03), reps)
        print(f"{'Robot.track of examples/trajectories/S.csv (38 points)':58} {ms(t)} {ms(r)}")
    print(f"warm-started 38-point batch: {warm * 1e3:.3f} ms (target ≤ 1.5 ms)")


def _touch(r):
    r.tip_m
    r.nodes
    return r


def _read_xy(path):
    rows = []
    header = None
    for line in path.read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if header is None:
            header = fields
            continue
        rows.append([float(fields[header.index("x_m")]), float(fields[header.index("y_m")])])
    return np.array(rows)


if __name__ == "__main__":
    main()
