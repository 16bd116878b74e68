"""SpatialRobot.inverse and SpatialRobot.track: round trips through the forward solve
(forward at the returned pressures puts the tip on the target to 1e-9 m), the pressure limits,
unreachable rows, agreement with `ancf track --json` on the shipped circle, and ValueErrors
that name the argument and its unit."""

import json
import math
import pathlib
import subprocess

import numpy as np
import pytest

import ancf

REPO = pathlib.Path(__file__).resolve().parents[3]
EXAMPLE = REPO / "examples" / "robots" / "spatial-three-chamber.toml"
CIRCLE = REPO / "examples" / "trajectories" / "spatial-circle.csv"
ANCF = REPO / "target" / "release" / "ancf"


@pytest.fixture(scope="module")
def robot():
    return ancf.Robot.from_toml(EXAMPLE)


def test_inverse_round_trip(robot):
    for p in ([60, 0, 20, 0, 80, 0], [0, 150, 0, 40, 0, 90], [200, 0, 0, 200, 0, 0]):
        target = robot.forward(p).tip_m
        r = robot.inverse(target)
        assert r.pressures_kpa.shape == (6,) and r.tip_m.shape == (3,)
        assert np.all(r.pressures_kpa >= 0) and np.all(r.pressures_kpa <= 200)
        assert np.linalg.norm(r.tip_m - target) < 1e-9
        # Independent: a fresh forward solve at the inverse's pressures.
        assert np.linalg.norm(robot.forward(r.pressures_kpa).tip_m - target) < 1e-9
        # Least pressure: no more criterion than the pressures that made the target.
        assert np.sum((r.pressures_kpa / 200) ** 2) <= np.sum((np.array(p) / 200) ** 2) + 1e-9
        d = r.to_dict()
        assert d["status"] == "ok" and d["target_m"] == list(target)


def test_track_circle_round_trip_and_cli(robot):
    lines = [l for l in CIRCLE.read_text().splitlines() if l and not l.startswith("#")]
    assert lines[0] == "t_s,x_m,y_m,z_m"
    rows = np.array([[float(v) for v in l.split(",")] for l in lines[1:]])
    targets = rows[:, 1:4]
    t = robot.track(targets)
    assert len(t) == 37 and t.unreachable == 0
    assert t.pressures_kpa.shape == (37, 6) and t.tip_m.shape == (37, 3)
    assert t.targets_m.shape == (37, 3) and t.status == ["ok"] * 37
    assert t.reachable.all()
    assert np.all(t.pressures_kpa >= 0) and np.all(t.pressures_kpa <= 200)
    assert np.max(np.linalg.norm(t.tip_m - targets, axis=1)) < 1e-9
    for i in range(0, 37, 6):
        assert np.linalg.norm(robot.forward(t.pressures_kpa[i]).tip_m - targets[i]) < 1e-9
    out = subprocess.run(
        [str(ANCF), "track", str(CIRCLE), "--robot", str(EXAMPLE), "--json"],
        check=True, capture_output=True, text=True).stdout
    cli = json.loads(out)
    np.testing.assert_array_equal(t.pressures_kpa, [p["pressures_kpa"] for p in cli["points"]])
    np.testing.assert_array_equal(t.tip_m, [p["tip_m"] for p in cli["points"]])
    assert cli["summary"]["ok"] == 37


def test_unreachable_rows(robot):
    t = robot.track([[0.02, 0, -0.295], [0.3, 0, 0], [0.021, 0, -0.295]])
    assert t.status == ["ok", "unreachable", "ok"]
    assert list(t.reachable) == [True, False, True]
    assert np.isnan(t.pressures_kpa[1]).all() and np.isnan(t.tip_m[1]).all()
    assert t.distance_m[1] > 0.01
    assert np.isfinite(t.pressures_kpa[[0, 2]]).all()
    with pytest.raises(ancf.UnreachableError, match="out of reach"):
        robot.inverse([0.3, 0, 0])


@pytest.mark.parametrize("call, match", [
    (lambda r: r.inverse([0.01, 0]), r"target_m must be 3 numbers \(x, y, z in m\), got 2"),
    (lambda r: r.inverse([0.01, 0, math.nan]), r"target_m must be finite \(x, y, z in m\)"),
    (lambda r: r.inverse("0,0,-0.29"), r"target_m must be a 1-D sequence of numbers \(m\)"),
    (lambda r: r.inverse([0, 0, -0.29], payload_kg="1"), r"payload_kg must be"),
    (lambda r: r.track([[0.01, 0]]), r"targets_m must be an \(m, 3\) array of tip positions \(x, y, z\), m"),
    (lambda r: r.track([0.01, 0, -0.29]), r"targets_m must be an \(m, 3\) array"),
    (lambda r: r.track([[0.01, 0, math.inf]]), r"targets_m .*row 0 is not finite"),
    (lambda r: r.track("abc"), r"targets_m must be an \(m, 3\) array"),
    (lambda r: r.track([[0.01, 0, -0.29]], payload_kg=-1), r"payload"),
])
def test_bad_input_is_a_value_error(robot, call, match):
    with pytest.raises(ValueError, match=match):
        call(robot)
