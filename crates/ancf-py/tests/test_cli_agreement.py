"""Python and the `ancf` CLI give the same numbers for the same inputs (bit for bit: both
run the same Rust code, and the CLI's JSON floats round-trip exactly)."""

import math

import numpy as np
import pytest

import ancf
from conftest import circle


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        (dict(pressures_kpa=[120, -80], payload_kg=0.03), ["--pressures-kpa=120,-80", "--payload-kg", "0.03"]),
        (dict(pressures_kpa=[-150.5, 100]), ["--pressures-kpa=-150.5,100"]),
        (dict(pressures_kpa=[200, 200], payload_kg=0.06), ["--pressures-kpa=200,200", "--payload-kg", "0.06"]),
        (dict(torques_n_m=[0.1, -0.05], payload_kg=0.02), ["--torques-n-m=0.1,-0.05", "--payload-kg", "0.02"]),
        (dict(pressures_kpa=[150, 0], payload_kg=0.06, base_angle_deg=0), ["--pressures-kpa=150,0", "--payload-kg", "0.06", "--base-angle-deg", "0"]),
        (dict(pressures_kpa=[50, -50], base_angle_deg=90), ["--pressures-kpa=50,-50", "--base-angle-deg", "90"]),
    ],
)
def test_forward_equals_cli_json(robot, cli, kwargs, flags):
    expected = cli.json("forward", *flags, "--json")
    f = robot.forward(**kwargs)
    assert f.to_dict() == expected
    assert f.tip_m.tolist() == [expected["tip"]["x_m"], expected["tip"]["y_m"]]
    assert f.tip_angle_rad == expected["tip"]["angle_rad"]
    assert f.nodes.tolist() == expected["nodes"]
    assert f.torques_n_m.tolist() == expected["torques_n_m"]
    assert f.iterations == expected["iterations"]
    assert f.residual == expected["residual"]


def test_forward_of_a_robot_file_equals_cli(tmp_path, cli):
    robot = ancf.Robot.from_dict(
        {
            "gravity_m_s2": 9.81,
            "base": {"angle_deg": -60, "offset_m": 0.01},
            "section": [
                {"length_m": 0.12, "elements": 6, "ei_n_m2": 0.02, "linear_density_kg_m": 0.4,
                 "chamber_coefficients_m3": [1.2e-6, -1.3e-6], "max_pressure_kpa": 150},
                {"length_m": 0.10, "elements": 5, "ei_n_m2": 0.015, "ea_n": 2.0e4, "linear_density_kg_m": 0.3,
                 "chamber_coefficients_m3": [1.4e-6], "max_pressure_kpa": 180},
            ],
        }
    )
    path = tmp_path / "robot.toml"
    path.write_text(robot.to_toml())
    assert ancf.Robot.from_toml(path) == robot
    expected = cli.json("forward", "--robot", path, "--pressures-kpa=90,60", "--payload-kg", "0.01", "--json")
    assert robot.forward(pressures_kpa=[90, 60], payload_kg=0.01).to_dict() == expected


def test_default_robot_file_of_the_cli_is_the_paper_robot(cli, tmp_path):
    text = cli("robot", "--print-default").stdout
    assert ancf.Robot.from_toml_str(text) == ancf.Robot.paper()


def _track_cli(cli, csv, payload_kg, allow=False):
    flags = ["track", csv, "--json", "--payload-kg", payload_kg]
    if allow:
        flags += ["--allow-unreachable", "--allow-branch-jumps"]
    return cli.json(*flags, ok=not allow)


def _assert_track_equal(result, expected):
    points = expected["points"]
    assert len(result) == len(points)
    assert result.status == [p["status"] for p in points]
    for i, p in enumerate(points):
        assert result.targets_m[i].tolist() == p["target_m"]
        assert result.payload_kg[i] == p["payload_kg"]
        if p["pressures_kpa"] is None:
            assert np.isnan(result.pressures_kpa[i]).all() and not result.reachable[i]
            assert result.iterations[i] == -1
        else:
            assert result.pressures_kpa[i].tolist() == p["pressures_kpa"], f"point {i}"
            assert result.torques_n_m[i].tolist() == p["torques_n_m"], f"point {i}"
            assert result.iterations[i] == p["iterations"]
    s = result.summary()
    for key in ("points", "ok", "branch_jumps", "unreachable", "max_abs_pressure_kpa"):
        assert s[key] == expected["summary"][key], key


def _has_track(cli):
    return cli("track", "--help", ok=False).returncode == 0


@pytest.mark.parametrize("name", ["S.csv", "circle.csv", "J.csv"])
@pytest.mark.parametrize("payload_kg", [0.0, 0.03])
def test_track_equals_cli_json(robot, cli, repo, name, payload_kg):
    if not _has_track(cli):
        pytest.skip("this ancf binary has no track command")
    csv = repo / "examples" / "trajectories" / name
    expected = _track_cli(cli, csv, payload_kg)
    targets = np.array([p["target_m"] for p in expected["points"]])
    _assert_track_equal(robot.track(targets, payload_kg=payload_kg), expected)


def test_track_with_jumps_unreachable_points_and_payloads_equals_cli(robot, cli, tmp_path):
    if not _has_track(cli):
        pytest.skip("this ancf binary has no track command")
    # A 3 cm circle at 30 g leaves its branch; (0.5, 0.5) m is out of reach; per-point payloads.
    pts = circle(0.03)
    pts = np.vstack([pts[:10], [[0.5, 0.5]], pts[10:]])
    payload = np.full(len(pts), 0.03)
    payload[5:8] = 0.0
    lines = ["x_m,y_m,payload_kg"] + [f"{x!r},{y!r},{m!r}" for (x, y), m in zip(pts.tolist(), payload.tolist())]
    csv = tmp_path / "t.csv"
    csv.write_text("\n".join(lines) + "\n")
    expected = _track_cli(cli, csv, 0.03, allow=True)
    result = robot.track(pts, payload_kg=payload)
    assert "unreachable" in result.status[10]
    assert result.summary()["unreachable"] >= 1
    _assert_track_equal(result, expected)


def test_single_inverse_equals_a_one_point_cli_track(robot, cli, tmp_path):
    if not _has_track(cli):
        pytest.skip("this ancf binary has no track command")
    csv = tmp_path / "one.csv"
    csv.write_text("x_m,y_m\n0.05,-0.28\n")
    expected = _track_cli(cli, csv, 0.03)["points"][0]
    inv = robot.inverse([0.05, -0.28], payload_kg=0.03)
    assert inv.pressures_kpa.tolist() == expected["pressures_kpa"]
    assert inv.torques_n_m.tolist() == expected["torques_n_m"]
    assert inv.iterations == expected["iterations"]
    assert math.isclose(inv.tip_m[0], 0.05, abs_tol=1e-9) and math.isclose(inv.tip_m[1], -0.28, abs_tol=1e-9)
