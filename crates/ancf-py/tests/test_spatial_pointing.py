"""SpatialRobot.inverse(direction=) and SpatialRobot.track(directions=) on the three-section
example: round trips through the forward solve (forward at the returned pressures puts the
tip on the target to 1e-9 m and its tangent, tip_rotation's third column, on the direction
to 1e-7 degrees), agreement with `ancf track` on the same poses, and ValueErrors for bad
directions."""

import pathlib
import subprocess

import numpy as np
import pytest

import ancf

REPO = pathlib.Path(__file__).resolve().parents[3]
EXAMPLE = REPO / "examples" / "robots" / "spatial-three-section.toml"
ANCF = REPO / "target" / "release" / "ancf"


@pytest.fixture(scope="module")
def robot():
    return ancf.Robot.from_toml(EXAMPLE)


def angle_deg(a, b):
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b)), np.dot(a, b)))


def pose(robot, p):
    f = robot.forward(p)
    return f.tip_m, f.tip_rotation[:, 2]


def test_pointing_inverse_round_trip(robot):
    for p in ([60, 0, 20, 0, 80, 0, 0, 0, 40], [0, 120, 0, 40, 0, 90, 30, 0, 0]):
        target, d = pose(robot, p)
        r = robot.inverse(target, direction=3.0 * d)
        assert r.pressures_kpa.shape == (9,)
        assert np.all(r.pressures_kpa >= 0) and np.all(r.pressures_kpa <= 200)
        assert r.direction_error_deg < 1e-7 and angle_deg(r.tip_direction, d) < 1e-7
        tip, d3 = pose(robot, r.pressures_kpa)
        assert np.linalg.norm(tip - target) < 1e-9 and angle_deg(d3, d) < 1e-7
        crit = lambda v: np.sum((np.asarray(v) / 200.0) ** 2)
        assert crit(r.pressures_kpa) <= crit(p) + 1e-9
    plain = robot.inverse(target)
    assert plain.tip_direction is None and plain.direction_error_deg is None


def test_pointing_track_round_trip_and_cli(robot, tmp_path):
    poses = [pose(robot, [20 + 10 * k, 0, 0, 0, 30, 0, 0, 0, 25]) for k in range(4)]
    targets = np.array([t for t, _ in poses])
    dirs = np.array([d for _, d in poses])
    t = robot.track(targets, directions=dirs)
    assert t.reachable.all() and t.tip_directions.shape == (4, 3)
    assert np.all(t.direction_error_deg < 1e-7)
    for i in range(4):
        tip, d3 = pose(robot, t.pressures_kpa[i])
        assert np.linalg.norm(tip - targets[i]) < 1e-9 and angle_deg(d3, dirs[i]) < 1e-7
    assert robot.track(targets).tip_directions is None
    csv = tmp_path / "pointing.csv"
    csv.write_text("x_m,y_m,z_m,dir_x,dir_y,dir_z\n" + "".join(
        ",".join(repr(float(v)) for v in (*a, *b)) + "\n" for a, b in zip(targets, dirs)))
    out = subprocess.run([str(ANCF), "track", str(csv), "--robot", str(EXAMPLE), "--json"],
                         check=True, capture_output=True, text=True).stdout
    import json
    cli = json.loads(out)
    np.testing.assert_array_equal(t.pressures_kpa, [p["pressures_kpa"] for p in cli["points"]])


def test_bad_directions(robot):
    target, d = pose(robot, [0] * 9)
    with pytest.raises(ValueError, match="direction"):
        robot.inverse(target, direction=[0, 0, 0])
    with pytest.raises(ValueError, match="direction"):
        robot.inverse(target, direction=[0, 1])
    with pytest.raises(ValueError, match="directions"):
        robot.track([target], directions=[[0, 0, 0]])
    with pytest.raises(ValueError, match="directions has 2 rows"):
        robot.track([target], directions=[d, d])
