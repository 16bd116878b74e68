"""Shapes, dtypes, argument forms, robot descriptions and the Jacobian."""

import pickle

import numpy as np
import pytest

import ancf
from conftest import circle


def f64(a, shape):
    assert isinstance(a, np.ndarray), type(a)
    assert a.dtype == np.float64, a.dtype
    assert a.shape == shape, a.shape
    return a


def test_forward_result_has_the_documented_shapes(robot):
    f = robot.forward(pressures_kpa=[120, -80], payload_kg=0.03)
    n, s = robot.node_count, robot.sections
    assert (n, s) == (9, 2)
    f64(f.tip_m, (2,))
    f64(f.nodes, (n, 4))
    f64(f.torques_n_m, (s,))
    f64(f.pressures_kpa, (s,))
    assert isinstance(f.tip_angle_rad, float) and isinstance(f.iterations, int)
    assert isinstance(f.stable, bool) and f.stable and f.snap_throughs == 0
    assert f.payload_kg == 0.03 and f.base_angle_deg == -90.0
    assert 0 < f.solve_time_s < 0.1
    # The tip is the last node; the base node is clamped hanging down.
    assert f.tip_m.tolist() == f.nodes[-1, :2].tolist()
    assert f.nodes[0].tolist() == pytest.approx([0, 0, 0, -1], abs=1e-15)
    assert np.isclose(f.tip_angle_rad, np.arctan2(f.nodes[-1, 3], f.nodes[-1, 2]))
    # Torques: M = S1 P for P ≥ 0, −S2 P for P < 0.
    assert f.torques_n_m == pytest.approx([1.23e-6 * 120e3, 1.51e-6 * -80e3], rel=1e-12)
    # Arrays are made once and kept.
    assert f.nodes is f.nodes
    assert robot.forward(torques_n_m=[0.1, 0.0]).pressures_kpa is None


@pytest.mark.parametrize(
    "p",
    [[120, -80], (120.0, -80.0), np.array([120, -80]), np.array([120, -80], dtype=np.float32),
     np.array([0, 120, 0, -80], dtype=np.float64)[1::2], [np.float64(120), np.int64(-80)]],
)
def test_lists_tuples_and_arrays_are_accepted(robot, p):
    ref = robot.forward(pressures_kpa=[120.0, -80.0])
    assert robot.forward(pressures_kpa=p).tip_m.tolist() == ref.tip_m.tolist()


def test_inverse_result_has_the_documented_shapes_and_reaches_the_target(robot):
    inv = robot.inverse(np.array([0.05, -0.28]), payload_kg=0.03)
    f64(inv.pressures_kpa, (2,))
    f64(inv.torques_n_m, (2,))
    f64(inv.nodes, (9, 4))
    f64(inv.tip_m, (2,))
    assert inv.tip_m == pytest.approx([0.05, -0.28], abs=1e-9)
    assert inv.stable and inv.payload_kg == 0.03
    # Feedforward: commanding the pressures from rest gives the same tip.
    f = robot.forward(pressures_kpa=inv.pressures_kpa, payload_kg=0.03)
    assert f.tip_m == pytest.approx([0.05, -0.28], abs=1e-7)
    assert (np.abs(inv.pressures_kpa) <= robot.max_pressures_kpa).all()
    assert robot.inverse((0.05, -0.28), 0.03).pressures_kpa.tolist() == inv.pressures_kpa.tolist()


def test_inverse_all_lists_the_solutions_best_first(robot):
    sols = robot.inverse_all([0.05, -0.28], payload_kg=0.03)
    assert len(sols) >= 1
    best = robot.inverse([0.05, -0.28], payload_kg=0.03)
    assert sols[0].pressures_kpa.tolist() == best.pressures_kpa.tolist()
    for s in sols:
        assert s.tip_m == pytest.approx([0.05, -0.28], abs=1e-9)
    rel = [np.max(np.abs(s.pressures_kpa) / robot.max_pressures_kpa) for s in sols]
    assert rel == sorted(rel)


def test_track_result_has_the_documented_shapes(robot):
    pts = circle()
    m = len(pts)
    t = robot.track(pts, payload_kg=0.03)
    assert len(t) == m
    f64(t.pressures_kpa, (m, 2))
    f64(t.torques_n_m, (m, 2))
    f64(t.tip_m, (m, 2))
    f64(t.tip_angle_rad, (m,))
    f64(t.targets_m, (m, 2))
    f64(t.payload_kg, (m,))
    assert t.iterations.dtype == np.int64 and t.iterations.shape == (m,)
    assert t.reachable.dtype == np.bool_ and t.reachable.all()
    assert t.status == ["ok"] * m
    assert t.target_angles_rad is None
    assert t.tip_m == pytest.approx(pts, abs=1e-9)
    assert 0 < t.solve_time_s < 1
    f64(t.solve_times_s, (m,))
    assert t.solve_times_s.sum() <= t.solve_time_s
    assert t.pressures_kpa is t.pressures_kpa  # made once, then kept
    assert t.solution(-1).pressures_kpa.tolist() == t.pressures_kpa[-1].tolist()
    with pytest.raises(IndexError):
        t.solution(m)
    # Lists of pairs work too; an empty batch is an empty result.
    assert robot.track(pts.tolist(), 0.03).pressures_kpa.tolist() == t.pressures_kpa.tolist()
    empty = robot.track(np.zeros((0, 2)))
    assert len(empty) == 0 and empty.pressures_kpa.shape == (0, 2)


def test_unreachable_points_are_nan_rows_not_exceptions(robot):
    pts = np.vstack([circle()[:3], [[0.5, 0.5]], circle()[3:6]])
    t = robot.track(pts)
    assert t.status[3].startswith("unreachable: ")
    assert np.isnan(t.pressures_kpa[3]).all() and np.isnan(t.tip_m[3]).all()
    assert t.iterations[3] == -1 and not t.reachable[3] and t.solution(3) is None
    assert t.status[4] == "ok" and t.reachable.sum() == 6


def test_robot_descriptions_round_trip(robot, tmp_path):
    d = robot.to_dict()
    assert d["section"][0]["ei_n_m2"] == 0.0231 and d["base"]["angle_deg"] == -90.0
    assert ancf.Robot.from_dict(d) == robot
    assert ancf.Robot.from_toml_str(robot.to_toml()) == robot
    path = tmp_path / "r.toml"
    path.write_text(robot.to_toml())
    assert ancf.Robot.from_toml(path) == robot
    assert ancf.Robot.from_toml(str(path)) == robot
    assert pickle.loads(pickle.dumps(robot)) == robot
    assert hash(ancf.Robot.from_dict(d)) == hash(robot) and {robot: 1}[ancf.Robot.paper()] == 1
    # numpy values and tuples are fine in a dict; defaults apply as in a file.
    sec = dict(d["section"][0], chamber_coefficients_m3=np.array([1e-6]), length_m=np.float64(0.1))
    r = ancf.Robot.from_dict({"section": (sec,)})
    assert r.sections == 1 and r.gravity_m_s2 == 9.81 and r.base_angle_deg == -90.0
    assert r.to_dict()["section"][0]["chamber_coefficients_m3"] == [1e-6]
    assert robot != r and robot != "robot"


def test_robot_properties(robot):
    assert robot.sections == 2 and robot.node_count == 9
    assert robot.length_m == pytest.approx(0.3056)
    assert robot.gravity_m_s2 == 9.81
    f64(robot.max_pressures_kpa, (2,))
    assert robot.max_pressures_kpa.tolist() == [200.0, 200.0]
    h = robot.with_base_angle_deg(0)
    assert h.base_angle_deg == 0.0 and robot.base_angle_deg == -90.0
    assert h.forward(pressures_kpa=[50, 0]).to_dict() == robot.forward(pressures_kpa=[50, 0], base_angle_deg=0).to_dict()
    assert "2 sections" in repr(robot)


def test_warm_start_stays_on_the_branch_and_agrees_with_a_cold_solve(robot):
    a = robot.forward(pressures_kpa=[100, -50], payload_kg=0.03)
    b = robot.forward(pressures_kpa=[101, -50], payload_kg=0.03, start=a)
    c = robot.forward(pressures_kpa=[101, -50], payload_kg=0.03)
    assert b.tip_m == pytest.approx(c.tip_m, abs=1e-9)
    assert b.iterations < c.iterations
    inv = robot.inverse([0.05, -0.28], 0.03)
    nxt = robot.inverse([0.051, -0.28], 0.03, start=inv)
    assert nxt.tip_m == pytest.approx([0.051, -0.28], abs=1e-9)
    with pytest.raises(ValueError, match="another robot"):
        robot.forward(pressures_kpa=[1, 1], start=robot.forward(pressures_kpa=[1, 1], base_angle_deg=0))


def test_actuation_jacobian_matches_finite_differences(robot):
    m = np.array([0.1, -0.05])
    j = robot.actuation_jacobian(torques_n_m=m, payload_kg=0.03)
    f64(j.tip_per_n_m, (3, 2))
    f64(j.tip_per_kpa, (3, 2))
    f64(j.nodes_per_n_m, (9, 4, 2))
    assert (j.nodes_per_n_m[0] == 0).all()
    h = 1e-6
    for i in range(2):
        dm = np.zeros(2)
        dm[i] = h
        a = robot.forward(torques_n_m=m + dm, payload_kg=0.03)
        b = robot.forward(torques_n_m=m - dm, payload_kg=0.03)
        fd_tip = (a.tip_m - b.tip_m) / (2 * h)
        fd_angle = (a.tip_angle_rad - b.tip_angle_rad) / (2 * h)
        assert j.tip_per_n_m[:2, i] == pytest.approx(fd_tip, rel=1e-5, abs=1e-7)
        assert j.tip_per_n_m[2, i] == pytest.approx(fd_angle, rel=1e-5, abs=1e-7)
        assert j.nodes_per_n_m[-1, :2, i] == pytest.approx(fd_tip, rel=1e-5, abs=1e-7)
    # Per kPa: section 1 at + torque feeds chamber 1 (1.23e-6 m³), section 2 at − torque
    # chamber 2 (|S| = 1.51e-6 m³); 1 kPa = 1e3 Pa.
    assert j.tip_per_kpa[:, 0] == pytest.approx(j.tip_per_n_m[:, 0] * 1.23e-3, rel=1e-12)
    assert j.tip_per_kpa[:, 1] == pytest.approx(j.tip_per_n_m[:, 1] * 1.51e-3, rel=1e-12)
    f = robot.forward(torques_n_m=m, payload_kg=0.03)
    assert f.actuation_jacobian().tip_per_n_m.tolist() == j.tip_per_n_m.tolist()


def three_sections():
    sec = {"length_m": 0.1, "elements": 4, "ei_n_m2": 0.02, "linear_density_kg_m": 0.3,
           "chamber_coefficients_m3": [1.3e-6, -1.4e-6], "max_pressure_kpa": 200}
    return ancf.Robot.from_dict({"section": [sec, dict(sec, ei_n_m2=0.017), dict(sec, ei_n_m2=0.014)]})


def test_three_sections_take_a_tip_angle():
    r = three_sections()
    f = r.forward(pressures_kpa=[60, -40, 80], payload_kg=0.01)
    assert f.torques_n_m.shape == (3,) and f.nodes.shape == (13, 4)
    inv = r.inverse(f.tip_m, 0.01, target_angle_rad=f.tip_angle_rad)
    assert inv.pressures_kpa.shape == (3,)
    g = r.forward(pressures_kpa=inv.pressures_kpa, payload_kg=0.01)
    assert g.tip_m == pytest.approx(f.tip_m, abs=1e-7)
    assert g.tip_angle_rad == pytest.approx(f.tip_angle_rad, abs=1e-6)
    with pytest.raises(ValueError, match="angle"):
        r.inverse(f.tip_m)
    # A short pose trajectory of reachable poses (forward solves along a pressure ramp).
    poses = [r.forward(pressures_kpa=[60 + 3 * k, -40, 80 - 2 * k], payload_kg=0.01) for k in range(4)]
    pts = np.array([p.tip_m for p in poses])
    angles = np.array([p.tip_angle_rad for p in poses])
    t = r.track(pts, 0.01, target_angles_rad=angles)
    assert t.pressures_kpa.shape == (4, 3) and t.status == ["ok"] * 4
    # The pose has several solutions; whichever was chosen reproduces the pose.
    for k in range(4):
        g = r.forward(pressures_kpa=t.pressures_kpa[k], payload_kg=0.01)
        assert g.tip_m == pytest.approx(pts[k], abs=1e-7)
        assert g.tip_angle_rad == pytest.approx(angles[k], abs=1e-6)
    assert t.target_angles_rad.tolist() == angles.tolist()
    with pytest.raises(ValueError, match="angle"):
        r.track(pts, 0.01)


def test_the_formulation_key_selects_the_element_energy(robot):
    d = robot.to_dict()
    assert "formulation" not in d  # the default is left out
    acc = ancf.Robot.from_dict(dict(d, formulation="accurate"))
    assert acc != robot and acc.to_dict()["formulation"] == "accurate"
    assert ancf.Robot.from_dict(acc.to_dict()) == acc
    assert ancf.Robot.from_toml_str(acc.to_toml()) == acc
    assert ancf.Robot.from_dict(dict(d, formulation="paper")) == robot
    a = acc.forward(pressures_kpa=[120, -80], payload_kg=0.03).tip_m
    p = robot.forward(pressures_kpa=[120, -80], payload_kg=0.03).tip_m
    assert 1e-6 < np.hypot(a[0] - p[0], a[1] - p[1]) < 2e-3
    with pytest.raises(ValueError, match="formulation"):
        ancf.Robot.from_dict(dict(d, formulation="exact"))
