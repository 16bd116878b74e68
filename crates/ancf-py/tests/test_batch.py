"""The batch API equals the per-point API, a Tracker continues across batches, and batches
release the GIL."""

import threading
import time

import numpy as np
import pytest

import ancf
from conftest import circle


def test_track_equals_point_by_point_inverse(robot):
    pts = circle(0.02)
    batch = robot.track(pts, payload_kg=0.03)
    assert batch.status == ["ok"] * len(pts)
    prev = None
    for i, p in enumerate(pts):
        one = robot.inverse(p, payload_kg=0.03, start=prev)
        assert one.pressures_kpa.tolist() == batch.pressures_kpa[i].tolist(), f"point {i}"
        assert one.torques_n_m.tolist() == batch.torques_n_m[i].tolist()
        assert one.nodes.tolist() == batch.solution(i).nodes.tolist()
        assert one.iterations == batch.iterations[i]
        prev = one


def test_per_point_payloads_equal_separate_calls(robot):
    pts = circle(0.02)[:12]
    payload = np.where(np.arange(12) < 6, 0.0, 0.03)
    batch = robot.track(pts, payload_kg=payload)
    assert batch.payload_kg.tolist() == payload.tolist()
    prev = None
    for i, p in enumerate(pts):
        one = robot.inverse(p, payload_kg=payload[i], start=prev)
        assert one.pressures_kpa.tolist() == batch.pressures_kpa[i].tolist(), f"point {i}"
        prev = one


def test_track_is_repeatable(robot):
    pts = circle(0.02)
    a = robot.track(pts, 0.03)
    b = robot.track(pts, 0.03)  # the cached tracker is reset: the same answers
    c = ancf.Robot.paper().track(pts, 0.03)  # a new robot: a new tracker and atlas
    assert a.pressures_kpa.tolist() == b.pressures_kpa.tolist() == c.pressures_kpa.tolist()


def test_a_tracker_continues_across_batches(robot):
    pts = circle(0.02)
    whole = robot.track(pts, 0.03)
    tracker = robot.tracker()
    assert tracker.last is None and tracker.robot == robot
    first = tracker.track(pts[:10], 0.03)
    rest = tracker.track(pts[10:], 0.03)
    pieces = np.vstack([first.pressures_kpa, rest.pressures_kpa])
    assert pieces.tolist() == whole.pressures_kpa.tolist()
    assert tracker.last.pressures_kpa.tolist() == whole.pressures_kpa[-1].tolist()
    # The next lap starts warm from the last point (the first, on a closed circle).
    lap = tracker.track(pts, 0.03)
    assert lap.status == ["ok"] * len(pts)
    assert lap.pressures_kpa[0] == pytest.approx(whole.pressures_kpa[0], abs=1e-6)
    tracker.reset()
    assert tracker.last is None
    assert tracker.track(pts, 0.03).pressures_kpa.tolist() == whole.pressures_kpa.tolist()


def test_a_tracker_of_another_base_angle_is_its_own(robot):
    t = robot.tracker(base_angle_deg=-80)
    assert t.robot.base_angle_deg == -80
    r = t.track(circle(0.02)[:5] + [0.02, 0.0], 0.0)
    assert r.status == ["ok"] * 5
    direct = robot.track(circle(0.02)[:5] + [0.02, 0.0], 0.0, base_angle_deg=-80)
    assert r.pressures_kpa.tolist() == direct.pressures_kpa.tolist()


def test_track_releases_the_gil():
    robot = ancf.Robot.paper()
    pts = np.vstack([circle(0.02)] * 8)  # 312 points, several ms
    robot.track(pts[:2], 0.03)  # atlas built before timing
    span = {}
    done = threading.Event()

    def work():
        span["enter"] = time.perf_counter()
        robot.track(pts, 0.03)
        span["exit"] = time.perf_counter()
        done.set()

    t = threading.Thread(target=work)
    stamps = []
    t.start()
    while not done.is_set():
        stamps.append(time.perf_counter())
    t.join()
    inside = sum(span["enter"] < s < span["exit"] for s in stamps)
    # Had the batch held the GIL, this thread could not have run while it was in Rust.
    duration_ms = (span["exit"] - span["enter"]) * 1e3
    assert inside > 100, f"{inside} steps of this thread during the {duration_ms:.1f} ms batch"


def test_concurrent_tracks_agree(robot):
    pts = circle(0.02)
    ref = robot.track(pts, 0.03).pressures_kpa.tolist()
    out = [None] * 4

    def work(i):
        out[i] = robot.track(pts, 0.03).pressures_kpa.tolist()

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert all(o == ref for o in out)
