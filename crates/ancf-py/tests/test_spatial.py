"""Spatial robots from Python: `Robot.from_toml` on a `dimensions = 3` file gives a
SpatialRobot whose forward returns 3-D arrays, checked against the arc formula (a weightless
arm with one chamber pressurised) and against the CLI's JSON."""

import json
import math
import pathlib
import subprocess

import numpy as np
import pytest

import ancf

REPO = pathlib.Path(__file__).resolve().parents[3]
EXAMPLE = REPO / "examples" / "robots" / "spatial-three-chamber.toml"
ANCF = REPO / "target" / "release" / "ancf"


def test_a_spatial_file_gives_a_spatial_robot():
    robot = ancf.Robot.from_toml(EXAMPLE)
    assert isinstance(robot, ancf.SpatialRobot)
    assert robot.dimensions == 3
    assert robot.sections == 2 and robot.chambers == 6
    assert robot.max_pressures_kpa.shape == (6,)
    assert ancf.Robot.paper().dimensions == 2
    assert ancf.Robot.from_toml(REPO / "examples" / "robots" / "paper.toml").dimensions == 2
    assert ancf.Robot.from_toml_str(EXAMPLE.read_text()).dimensions == 3


def test_forward_shapes_and_the_arc_formula():
    text = EXAMPLE.read_text().replace("gravity_m_s2 = [0.0, 0.0, -9.81]", "gravity_m_s2 = [0.0, 0.0, 0.0]")
    robot = ancf.Robot.from_toml_str(text)
    r = robot.forward(pressures_kpa=[0, 150, 0, 0, 0, 0])
    assert r.tip_m.shape == (3,)
    assert r.backbone_m.shape[1] == 3 and r.backbone_m.shape[0] >= 3
    assert r.tip_rotation.shape == (3, 3) and r.tip_quaternion.shape == (4,)
    np.testing.assert_array_equal(r.backbone_m[-1], r.tip_m)
    # One arc of curvature 1000·p·S/EI in the plane of the chamber at 120°, then straight.
    k, l = 1e3 * 150 * 1.23e-6 / 0.0231, 0.1528
    phi = k * l
    u = (1 - math.cos(phi)) / k + l * math.sin(phi)
    w = math.sin(phi) / k + l * math.cos(phi)
    a = math.radians(120)
    want = [-u * math.cos(a), u * math.sin(a), -w]
    np.testing.assert_allclose(r.tip_m, want, atol=2e-5)
    assert r.stable and r.negative_pivots == 0


def test_forward_matches_the_cli_json():
    p = [0, 100, 100, 0, 0, 150]
    r = ancf.Robot.from_toml(EXAMPLE).forward(p, payload_kg=0.02)
    out = subprocess.run(
        [str(ANCF), "forward", "--robot", str(EXAMPLE), "--pressures-kpa=" + ",".join(map(str, p)),
         "--payload-kg", "0.02", "--json"],
        check=True, capture_output=True, text=True).stdout
    cli = json.loads(out)
    np.testing.assert_array_equal(r.tip_m, cli["tip_m"])
    np.testing.assert_array_equal(r.backbone_m, cli["backbone_m"])
    assert r.to_dict() == cli


@pytest.mark.parametrize("p, match", [
    ([-1, 0, 0, 0, 0, 0], "chamber 1 has -1 kPa"),
    ([0, 0, 0, 0, 0], "5 values given"),
    ([0, 0, 0, 0, 0, 300], "above its section's max_pressure_kpa"),
    ([0, 0, 0, 0, 0, float("nan")], "chamber 6"),
])
def test_bad_pressures_are_value_errors(p, match):
    with pytest.raises(ValueError, match=match):
        ancf.Robot.from_toml(EXAMPLE).forward(p)


def test_a_bad_spatial_file_is_a_value_error():
    with pytest.raises(ValueError, match="same angle"):
        ancf.Robot.from_toml_str(EXAMPLE.read_text().replace("angle_deg = 120.0", "angle_deg = 0.0", 1))
