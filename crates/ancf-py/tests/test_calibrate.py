"""ancf.calibrate: the same report as `ancf calibrate --json`, data as a path or a dict,
exact recovery of known parameters from poses the forward model made, the fitted robot, and
one-line errors."""

import math

import numpy as np
import pytest

import ancf

POSES = "examples/data/poses.csv"


def _strip_time(d):
    d = dict(d)
    d["solver"] = {k: v for k, v in d["solver"].items() if k != "time_ms"}
    return d


def test_calibrate_equals_cli_json(robot, cli, repo):
    expected = cli.json(
        "calibrate", "--data", POSES, "--fit", "ei,chambers,density", "--holdout", "0.25", "--seed", "3", "--json"
    )
    r = ancf.calibrate(robot, str(repo / POSES), ["ei", "chambers", "density"], holdout=0.25, seed=3)
    got = r.to_dict()
    got["data"] = expected["data"]
    got["robot"] = expected["robot"]
    got["warnings"] = [w.replace(str(repo / POSES), POSES) for w in got["warnings"]]
    assert _strip_time(got) == _strip_time(expected)
    assert [p["name"] for p in r.parameters][:3] == [
        "section1.ei_n_m2",
        "section2.ei_n_m2",
        "section1.chamber_coefficients_m3[0]",
    ]
    assert r.correlation.shape == (8, 8)
    assert r.holdout["fitted"]["rms_m"] < 1e-3 < r.holdout["start"]["rms_m"]
    assert r.unused_columns == ["frame"]


def test_dict_data_equals_the_file_and_lost_markers_are_skipped(robot, repo):
    lines = [l for l in (repo / POSES).read_text().splitlines() if l and not l.startswith("#")]
    names = lines[0].split(",")
    rows = np.array([[float(v) for v in l.split(",")] for l in lines[1:]])
    data = {n: rows[:, k] for k, n in enumerate(names) if n != "frame"}
    from_file = ancf.calibrate(robot, repo / POSES, "ei,chambers", threads=1)
    from_dict = ancf.calibrate(robot, data, ["ei", "chambers"], threads=2)
    assert [p["value"] for p in from_dict.parameters] == [p["value"] for p in from_file.parameters]
    assert from_dict.unused_columns == []
    # A lost marker: its residual is skipped, not zero.
    data["s1_x_m"] = data["s1_x_m"].copy()
    data["s1_y_m"] = data["s1_y_m"].copy()
    data["s1_x_m"][0] = data["s1_y_m"][0] = math.nan
    lost = ancf.calibrate(robot, data, ["ei", "chambers"])
    counts = {m["marker"]: m["count"] for m in lost.residuals["markers"]}
    assert counts == {"s1": 47, "tip": 48}


def test_known_parameters_are_recovered_from_forward_poses(robot):
    truth = robot.to_dict()
    truth["section"][0]["ei_n_m2"] = 0.027
    truth["section"][1]["chamber_coefficients_m3"] = [1.6e-6, -1.3e-6]
    true_robot = ancf.Robot.from_dict(truth)
    cols = {k: [] for k in ["p1_kpa", "p2_kpa", "payload_kg", "tip_x_m", "tip_y_m"]}
    for m in [0.0, 0.04]:
        for p1 in [-140, -20, 90, 170]:
            for p2 in [-160, -50, 60, 150]:
                f = true_robot.forward(pressures_kpa=[p1, p2], payload_kg=m)
                for k, v in zip(cols, [p1, p2, m, f.tip_m[0], f.tip_m[1]]):
                    cols[k].append(v)
    r = ancf.calibrate(robot, cols, ["ei", "chambers"])
    got = {p["name"]: p["value"] for p in r.parameters}
    assert got["section1.ei_n_m2"] == pytest.approx(0.027, rel=1e-8)
    assert got["section2.chamber_coefficients_m3[0]"] == pytest.approx(1.6e-6, rel=1e-8)
    assert got["section2.chamber_coefficients_m3[1]"] == pytest.approx(-1.3e-6, rel=1e-8)
    fitted = r.robot
    assert isinstance(fitted, ancf.Robot)
    assert fitted.to_dict()["section"][0]["ei_n_m2"] == pytest.approx(0.027, rel=1e-8)
    f = fitted.forward(pressures_kpa=[90, -50], payload_kg=0.04)
    t = true_robot.forward(pressures_kpa=[90, -50], payload_kg=0.04)
    assert np.allclose(f.tip_m, t.tip_m, atol=1e-9)
    assert "ei_n_m2 = 0.02" in r.robot_toml() and "ea_n =" not in r.robot_toml().replace("# ea_n =", "")


def test_bad_input_is_a_one_line_value_error(robot, repo):
    with pytest.raises(ValueError, match="unknown parameter group"):
        ancf.calibrate(robot, repo / POSES, ["stiffness"])
    mm = {"p1_kpa": [0, 10], "p2_kpa": [0, 0], "tip_x_m": [0.0, 0.05], "tip_y_m": [-0.3, -290.0]}
    with pytest.raises(ValueError, match=r"^data:3: tip_y_m.*millimetres"):
        ancf.calibrate(robot, mm, ["ei"])
    few = {"p1_kpa": [0], "p2_kpa": [0], "tip_x_m": [0.0], "tip_y_m": [-0.3]}
    with pytest.raises(ValueError, match="too few rows"):
        ancf.calibrate(robot, few, ["ei", "chambers"])
    with pytest.raises(ValueError, match="holdout"):
        ancf.calibrate(robot, repo / POSES, ["ei"], holdout=1.5)
    with pytest.raises(ValueError, match="loss"):
        ancf.calibrate(robot, repo / POSES, ["ei"], loss="l1")


def test_extension_groups_fit_and_are_written(robot, repo):
    r = ancf.calibrate(robot, repo / POSES, ["ei", "chambers", "density", "chamber-curves", "ei-pressure"])
    names = [p["name"] for p in r.parameters]
    assert "section1.chamber_quadratic_m3_per_kpa[0]" in names
    assert "section2.ei_per_kpa_n_m2" in names
    toml = r.robot_toml()
    assert "chamber_quadratic_m3_per_kpa" in toml and "ei_per_kpa_n_m2" in toml
    assert "plate_length_m" not in toml.replace("# plate_length_m", "")
    for p in r.parameters:
        lo, hi = p["ci95"]
        assert lo <= p["value"] <= hi
        if p["name"].endswith("ei_n_m2"):
            # Fitted in log space: the interval is asymmetric and stays positive.
            assert 0 < lo and hi - p["value"] > p["value"] - lo
