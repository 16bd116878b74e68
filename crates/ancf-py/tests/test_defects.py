"""Issue 10, Python: wrong-typed numbers raise ValueError naming the argument and its unit,
results pickle exactly, inverse_all has no near-duplicates, and Robot.from_dict errors name
the key without Rust type names."""

import pickle

import numpy as np
import pytest

import ancf
from conftest import circle

RUST_NAMES = ("f64", "f32", "usize", "u32", "u64", "i64", "struct ", "sequence", "File", "field")


@pytest.mark.parametrize(
    "call, name, unit",
    [
        (lambda r: r.forward(pressures_kpa=[1, 1], payload_kg="0.1"), "payload_kg", "kg"),
        (lambda r: r.forward(pressures_kpa=[1, 1], base_angle_deg="90"), "base_angle_deg", "degrees"),
        (lambda r: r.forward(pressures_kpa=[1, 1], payload_kg=[0.1]), "payload_kg", "kg"),
        (lambda r: r.forward(pressures_kpa="1,1"), "pressures_kpa", "kPa"),
        (lambda r: r.actuation_jacobian(pressures_kpa=[1, 1], payload_kg="0.1"), "payload_kg", "kg"),
        (lambda r: r.inverse([0.05, -0.28], payload_kg="0.1"), "payload_kg", "kg"),
        (lambda r: r.inverse([0.05, -0.28], base_angle_deg=object()), "base_angle_deg", "degrees"),
        (lambda r: r.inverse_all([0.05, -0.28], payload_kg=None), "payload_kg", "kg"),
        (lambda r: r.track(circle()[:3], payload_kg="0.1"), "payload_kg", "kg"),
        (lambda r: r.track(circle()[:3], base_angle_deg="0"), "base_angle_deg", "degrees"),
        (lambda r: r.tracker().track(circle()[:3], payload_kg="0.1"), "payload_kg", "kg"),
        (lambda r: r.with_base_angle_deg("90"), "base_angle_deg", "degrees"),
        (lambda r: r.workspace(samples="100"), "samples", "samples"),
        (lambda r: r.workspace(samples=100, cell_mm="1"), "cell_mm", "mm"),
        (lambda r: r.workspace(samples=100, payload_kg="0.1"), "payload_kg", "kg"),
        (lambda r: r.workspace(samples=100, threads=1.5), "threads", "threads"),
    ],
)
def test_wrong_typed_numbers_are_value_errors_naming_argument_and_unit(robot, call, name, unit):
    with pytest.raises(ValueError) as e:
        call(robot)
    assert not isinstance(e.value, TypeError)
    msg = str(e.value)
    assert name in msg and unit in msg, msg
    assert len(msg) < 300, msg


def _forward_results(robot):
    cold = robot.forward(pressures_kpa=[120, -80], payload_kg=0.03)
    warm = robot.forward(pressures_kpa=[130, -80], payload_kg=0.03, start=cold)
    torques = robot.forward(torques_n_m=[0.1, -0.05], base_angle_deg=0)
    return [cold, warm, torques]


def test_forward_results_pickle_exactly(robot):
    # (ints, numpy scalars and floats stay numbers for the typed arguments)
    a = robot.forward(pressures_kpa=[100, -50], payload_kg=np.float64(0.03), base_angle_deg=-90)
    b = robot.forward(pressures_kpa=[100.0, -50.0], payload_kg=0.03)
    assert np.array_equal(a.nodes, b.nodes)
    assert pickle.loads(pickle.dumps(a)) == b
    for f in _forward_results(robot):
        g = pickle.loads(pickle.dumps(f))
        assert type(g) is ancf.ForwardResult
        assert g == f
        assert g.to_dict() == f.to_dict()
        for attr in ("nodes", "tip_m", "torques_n_m", "plates_m"):
            assert np.array_equal(getattr(g, attr), getattr(f, attr)), attr
        assert (g.pressures_kpa is None) == (f.pressures_kpa is None)
        for attr in ("iterations", "residual", "stable", "snap_throughs", "solve_time_s",
                     "payload_kg", "base_angle_deg", "tip_angle_rad"):
            assert getattr(g, attr) == getattr(f, attr), attr
        # The restored result is a valid start for its robot: the same warm solve.
        r = ancf.Robot.paper().with_base_angle_deg(f.base_angle_deg)
        kw = dict(torques_n_m=list(f.torques_n_m)) if f.pressures_kpa is None else \
            dict(pressures_kpa=list(f.pressures_kpa))
        a = r.forward(**kw, payload_kg=f.payload_kg, start=f)
        b = r.forward(**kw, payload_kg=f.payload_kg, start=g)
        assert np.array_equal(a.nodes, b.nodes)
        # Its Jacobian too.
        ja, jb = f.actuation_jacobian(), g.actuation_jacobian()
        assert np.array_equal(ja.tip_per_n_m, jb.tip_per_n_m)


def test_inverse_results_and_jacobians_pickle_exactly(robot):
    inv = robot.inverse([0.05, -0.28], payload_kg=0.03)
    for i in [inv, *robot.inverse_all([0.05, -0.28], payload_kg=0.03)]:
        j = pickle.loads(pickle.dumps(i))
        assert type(j) is ancf.InverseResult and j == i
        for attr in ("pressures_kpa", "torques_n_m", "nodes", "tip_m"):
            assert np.array_equal(getattr(j, attr), getattr(i, attr)), attr
        for attr in ("iterations", "residual", "stable", "solve_time_s", "payload_kg"):
            assert getattr(j, attr) == getattr(i, attr), attr
        # A restored solution continues its branch exactly as the original.
        a = robot.inverse([0.052, -0.279], payload_kg=0.03, start=i)
        b = robot.inverse([0.052, -0.279], payload_kg=0.03, start=j)
        assert np.array_equal(a.pressures_kpa, b.pressures_kpa)
    jac = inv.actuation_jacobian()
    k = pickle.loads(pickle.dumps(jac))
    for attr in ("tip_per_n_m", "tip_per_kpa", "nodes_per_n_m"):
        assert np.array_equal(getattr(k, attr), getattr(jac, attr)), attr
    # A corrupted state is a ValueError, not a crash.
    with pytest.raises(ValueError, match="cannot restore"):
        ancf.ForwardResult._from_state('{"robot": 1}')


def test_inverse_all_at_the_rest_tip_has_no_near_duplicates(robot):
    rest = robot.forward(pressures_kpa=[0, 0])
    sols = robot.inverse_all(rest.tip_m)
    assert len(sols) == 1, [s.pressures_kpa for s in sols]
    assert np.max(np.abs(sols[0].nodes[:, :2] - rest.nodes[:, :2])) < 1e-4 * robot.length_m
    # Distinct branches elsewhere stay distinct (configurations centimetres apart).
    sols = robot.inverse_all([0.05, -0.28], payload_kg=0.03)
    for a in range(len(sols)):
        for b in range(a):
            d = np.max(np.hypot(*(sols[a].nodes[:, :2] - sols[b].nodes[:, :2]).T))
            assert d > 1e-3


def test_the_base_node_is_exact():
    f = ancf.Robot.paper().forward(pressures_kpa=[120, -80])
    assert f.nodes[0].tolist() == [0.0, 0.0, 0.0, -1.0]
    assert not any(np.signbit(v) and v == 0 for v in f.nodes[0])
    assert f.to_dict()["nodes"][0] == [0.0, 0.0, 0.0, -1.0]


def _mutated(change):
    d = ancf.Robot.paper().to_dict()
    change(d)
    return d


@pytest.mark.parametrize(
    "change, key",
    [
        (lambda d: d["section"][1].__setitem__("length_m", "0.1"), "section[1].length_m"),
        (lambda d: d["section"][0].__setitem__("elements", 2.5), "section[0].elements"),
        (lambda d: d["section"][0].__setitem__("elements", -1), "section[0].elements"),
        (lambda d: d["section"][0].pop("elements"), "elements"),
        (lambda d: d["section"][0].__setitem__("lenght_m", 0.1), "lenght_m"),
        (lambda d: d.__setitem__("base", [1, 2]), "base"),
        (lambda d: d.__setitem__("section", {"a": 1}), "section"),
        (lambda d: d.__setitem__("gravity_m_s2", "9.81"), "gravity_m_s2"),
        (lambda d: d.__setitem__("section", [1, 2]), "section[0]"),
    ],
)
def test_from_dict_errors_name_the_key_without_rust_names(change, key):
    with pytest.raises(ValueError) as e:
        ancf.Robot.from_dict(_mutated(change))
    msg = str(e.value)
    assert key in msg, msg
    for rust in RUST_NAMES:
        assert rust not in msg, f"{msg!r} says {rust!r}"


def test_reprs_count_in_the_singular_at_one(robot):
    assert "1 point," in repr(robot.track(circle()[:1]))
    assert "2 sections" in repr(robot)


def test_workspace_results_pickle_exactly(robot):
    for kw in (dict(samples=300), dict(samples=300, estimator="points", return_samples=True)):
        w = robot.workspace(**kw)
        v = pickle.loads(pickle.dumps(w))
        assert type(v) is ancf.WorkspaceResult
        assert v.to_dict() == w.to_dict()
        assert repr(v) == repr(w)
        assert np.array_equal(v.boundary_m, w.boundary_m)
        for attr in ("payload_kg", "area_m2", "reduction_pct", "samples", "failed"):
            assert getattr(v, attr) == getattr(w, attr), attr
        if kw.get("return_samples"):
            assert np.array_equal(v.tips_m, w.tips_m, equal_nan=True)
            assert np.array_equal(v.pressures_kpa, w.pressures_kpa)
    # A list of results (several payloads) pickles as a list.
    ws = robot.workspace(payload_kg=[0.0, 0.03], samples=300)
    assert [x.to_dict() for x in pickle.loads(pickle.dumps(ws))] == [x.to_dict() for x in ws]


def test_track_results_pickle_exactly(robot):
    targets = np.vstack([circle()[:10], [[0.5, 0.5]], circle()[10:20]])
    for t in (robot.track(targets, payload_kg=0.03), robot.tracker().track(circle()[:5])):
        u = pickle.loads(pickle.dumps(t))
        assert type(u) is ancf.TrackResult
        assert len(u) == len(t) and repr(u) == repr(t)
        assert u.status == t.status and u.summary() == t.summary()
        for attr in ("pressures_kpa", "torques_n_m", "tip_m", "targets_m", "payload_kg",
                     "iterations", "reachable", "solve_times_s"):
            assert np.array_equal(getattr(u, attr), getattr(t, attr), equal_nan=True), attr
        assert u.solve_time_s == t.solve_time_s
        for i in range(len(t)):
            a, b = t.solution(i), u.solution(i)
            assert (a is None) == (b is None)
            if a is not None:
                assert a == b
    assert any(s.startswith("unreachable") for s in robot.track(targets).status)
