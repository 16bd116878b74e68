"""SpatialRobot.replay (through the report layer's spatial replay, as `ancf replay`): a track's
pressures replayed give its tips back; each replayed tip is an independent cold forward solve
at those pressures; NaN rows skip; per-row payloads; the CLI's JSON has the same keys and
values; bad pressures are ValueErrors naming the row. And the planar InverseResult.to_dict()
is `ancf inverse --json`."""

import json
import pathlib
import subprocess

import numpy as np
import pytest

import ancf

REPO = pathlib.Path(__file__).resolve().parents[3]
EXAMPLE = REPO / "examples" / "robots" / "spatial-three-chamber.toml"
ANCF = REPO / "target" / "release" / "ancf"


@pytest.fixture(scope="module")
def robot():
    return ancf.Robot.from_toml(EXAMPLE)


def circle(n=13):
    a = np.linspace(0, 2 * np.pi, n)
    return np.column_stack([0.04 * np.cos(a), 0.04 * np.sin(a), np.full(n, -0.29)])


def test_a_track_replayed_gives_its_tips(robot):
    t = robot.track(circle(), payload_kg=0.01)
    r = robot.replay(t.pressures_kpa, payload_kg=0.01)
    assert len(r) == 13 and r.tip_m.shape == (13, 3) and r.tip_quaternion.shape == (13, 4)
    assert r.status == ["ok"] * 13 and r.ok.all() and r.stable.all() and r.unstable == 0
    assert np.max(np.linalg.norm(r.tip_m - t.tip_m, axis=1)) < 1e-8
    np.testing.assert_allclose(np.linalg.norm(r.tip_quaternion, axis=1), 1.0, atol=1e-12)
    for i in (0, 6, 12):
        cold = robot.forward(t.pressures_kpa[i], payload_kg=0.01).tip_m
        assert np.linalg.norm(cold - r.tip_m[i]) < 1e-9


def test_nan_rows_skip_and_payload_per_row(robot):
    p = np.array([[100, 0, 0, 0, 50, 0], [np.nan] * 6, [0, 120, 0, 40, 0, 0]], float)
    r = robot.replay(p, payload_kg=[0.0, 0.0, 0.03])
    assert r.status[1].startswith("skipped") and np.isnan(r.tip_m[1]).all()
    assert not r.ok[1]
    cold = robot.forward(p[2], payload_kg=0.03).tip_m
    assert np.linalg.norm(cold - r.tip_m[2]) < 1e-9
    d = r.to_dict()
    assert d["summary"]["skipped"] == 1 and d["points"][2]["payload_kg"] == 0.03


def test_to_dict_is_the_cli_json(robot, tmp_path):
    p = np.array([[100, 0, 0, 0, 50, 0], [60, 0, 20, 0, 80, 0]], float)
    f = tmp_path / "p.csv"
    f.write_text("p1_kpa,p2_kpa,p3_kpa,p4_kpa,p5_kpa,p6_kpa\n"
                 + "\n".join(",".join(repr(float(v)) for v in row) for row in p) + "\n")
    out = subprocess.run([str(ANCF), "replay", str(f), "--robot", str(EXAMPLE), "--json"],
                         check=True, capture_output=True, text=True).stdout
    cli = json.loads(out)
    d = robot.replay(p).to_dict()
    assert set(d["points"][0]) == set(cli["points"][0])
    assert set(d["summary"]) == set(cli["summary"])
    for a, b in zip(d["points"], cli["points"]):
        np.testing.assert_allclose(a["tip_m"], b["tip_m"], rtol=0, atol=1e-15)
        assert a["status"] == b["status"]


@pytest.mark.parametrize("bad, needle", [
    ([[10, 0, -1, 0, 0, 0]], "row 0: pressures_kpa: chamber 3 has -1 kPa"),
    ([[10, 0, 0, 0, 0, 0], [10, 0, 0, 0, 250, 0]], "row 1: pressures_kpa: chamber 5 has 250 kPa"),
    ([[10, 0, np.nan, 0, 0, 0]], "row 0 has NaN for some chambers only"),
    ([[10, 0, 0]], "(m, 6) array"),
])
def test_bad_pressures_name_the_row(robot, bad, needle):
    with pytest.raises(ValueError, match=None) as e:
        robot.replay(np.array(bad, float))
    assert needle in str(e.value), str(e.value)


def test_planar_inverse_to_dict_is_the_cli_json():
    r = ancf.Robot.paper().inverse([0.05, -0.28], payload_kg=0.03)
    d = r.to_dict()
    out = subprocess.run([str(ANCF), "inverse", "--target-m=0.05,-0.28", "--payload-kg", "0.03",
                          "--json"], check=True, capture_output=True, text=True).stdout
    cli = json.loads(out)
    assert set(d) == set(cli)
    for k in ("pressures_kpa", "torques_n_m", "tip_m", "nodes"):
        np.testing.assert_allclose(d[k], cli[k], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(d["pressures_kpa"], r.pressures_kpa)
    assert d["dimensions"] == 2 and d["stable"] is True
