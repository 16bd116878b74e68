"""Issue 10, the last Python leftovers: wrong-typed numbers of identify_flexural,
identify_chambers, calibrate, Rig and Controller raise ValueError naming the argument and
its unit; FlexuralResult, ChambersResult and CalibrationResult pickle exactly (and compare
with ==); Tracker, Controller and Rig refuse pickling with a TypeError that says why; the
identify reprs count in proper singular and plural."""

import pickle

import numpy as np
import pytest

import ancf

L = 0.1528
POSES = "examples/data/poses.csv"
BENDING = [  # chamber, pressure_kpa, angle_deg
    (1, 40, 17.9), (1, 80, 36.8), (1, 120, 54.9), (1, 160, 74.2),
    (2, 40, -20.6), (2, 80, -41.3), (2, 120, -60.2), (2, 160, -82.4),
]
C, P, A = (np.array(BENDING)[:, i] for i in range(3))


def flexural(**kw):
    args = dict(length_m=L, linear_density_kg_m=0.5, tip_mass_kg=[0.02, 0.03, 0.05],
                deflection_m=[-0.0212, -0.0301, -0.0447])
    args.update(kw)
    return ancf.identify_flexural(**args)


def chambers(**kw):
    args = dict(ei_n_m2=0.0231, length_m=L, chamber=C.astype(int), pressure_kpa=P, angle_deg=A)
    args.update(kw)
    return ancf.identify_chambers(**args)


def rig_open(**kw):
    # Every argument is checked before the port is opened.
    return ancf.Rig.open("/nonexistent-ancf-port", **kw)


def set_pressures_str():
    with ancf.Rig.mock() as rig:
        rig.set_pressures("100,0")


@pytest.mark.parametrize(
    "call, name, unit",
    [
        (lambda r: flexural(length_m="0.15"), "length_m", " m"),
        (lambda r: flexural(linear_density_kg_m="0.5"), "linear_density_kg_m", "kg/m"),
        (lambda r: flexural(elements="4"), "elements", "elements"),
        (lambda r: flexural(elements=4.5), "elements", "elements"),
        (lambda r: flexural(ea_n="3e4"), "ea_n", " N"),
        (lambda r: flexural(gravity_m_s2="9.81"), "gravity_m_s2", "m/s²"),
        (lambda r: chambers(ei_n_m2="0.0231"), "ei_n_m2", "N·m²"),
        (lambda r: chambers(length_m=b"0.15"), "length_m", " m"),
        (lambda r: chambers(elements="6", torque_from="model"), "elements", "elements"),
        (lambda r: chambers(ea_n=object(), torque_from="model"), "ea_n", " N"),
        (lambda r: chambers(degree="2"), "degree", "degree"),
        (lambda r: chambers().toml_section(max_pressure_kpa="200"), "max_pressure_kpa", "kPa"),
        (lambda r: chambers().toml_section(linear_density_kg_m="0.5"), "linear_density_kg_m",
         "kg/m"),
        (lambda r: chambers().toml_section(elements="4"), "elements", "elements"),
        (lambda r: ancf.calibrate(r, POSES, "ei", holdout="0.25"), "holdout", "fraction"),
        (lambda r: ancf.calibrate(r, POSES, "ei", seed="3"), "seed", "whole number"),
        (lambda r: ancf.calibrate(r, POSES, "ei", threads="2"), "threads", "threads"),
        (lambda r: ancf.Controller(r, gain="0.5"), "gain", "gain"),
        (lambda r: ancf.Controller(r).target([0.05, -0.28], payload_kg="0.1"), "payload_kg",
         "kg"),
        (lambda r: ancf.Controller(r).target([0.05, -0.28], target_angle_rad="0"),
         "target_angle_rad", "rad"),
        (lambda r: rig_open(baud="115200"), "baud", "bit/s"),
        (lambda r: rig_open(watchdog_ms="500"), "watchdog_ms", "ms"),
        (lambda r: rig_open(boot_wait_ms="0"), "boot_wait_ms", "ms"),
        (lambda r: rig_open(reply_timeout_ms=0.2), "reply_timeout_ms", "ms"),
        (lambda r: set_pressures_str(), "kpa", "kPa"),
    ],
)
def test_wrong_typed_numbers_are_value_errors_naming_argument_and_unit(
    robot, repo, monkeypatch, call, name, unit
):
    monkeypatch.chdir(repo)
    with pytest.raises(ValueError) as e:
        call(robot)
    assert not isinstance(e.value, TypeError)
    msg = str(e.value)
    assert name in msg and unit in msg, msg
    assert "\n" not in msg and len(msg) < 300, msg


@pytest.mark.parametrize(
    "call",
    [
        lambda: rig_open(watchdog_ms=-1),
        lambda: rig_open(boot_wait_ms=-5),
        lambda: rig_open(baud=-9600),
        lambda: rig_open(baud=2**40),
        lambda: ancf.calibrate(ancf.Robot.paper(), POSES, "ei", seed=-1),
    ],
)
def test_out_of_range_whole_numbers_are_value_errors(repo, monkeypatch, call):
    # Were OverflowError (a negative for an unsigned argument) before.
    monkeypatch.chdir(repo)
    with pytest.raises(ValueError) as e:
        call()
    assert not isinstance(e.value, (TypeError, OverflowError))


def test_right_types_still_pass():
    # ints, numpy scalars and floats stay numbers.
    a = flexural(length_m=np.float64(L), elements=np.int64(4), linear_density_kg_m=np.float32(0.5))
    b = flexural(length_m=L, elements=4)
    assert a == b
    assert chambers(degree=np.int64(2)) == chambers(degree=2)


def _flexural_results():
    return [
        flexural(),
        ancf.identify_flexural(L, 0.5, 0.05, -0.0447, elements=1),
        flexural(ea_n=3e4, gravity_m_s2=9.0, units_checked=True),
    ]


def test_flexural_results_pickle_exactly():
    results = _flexural_results()
    for f in results:
        g = pickle.loads(pickle.dumps(f))
        assert type(g) is ancf.FlexuralResult
        assert g == f
        assert g.to_dict() == f.to_dict()
        assert repr(g) == repr(f)
        assert g.toml_section() == f.toml_section()
        for attr in ("tip_mass_kg", "deflection_m", "model_deflection_m", "residuals_m"):
            assert np.array_equal(getattr(g, attr), getattr(f, attr)), attr
        for attr in ("ei_n_m2", "residual_m", "max_residual_m", "std_error_n_m2", "ci95_n_m2",
                     "ei_per_mm_n_m2", "n_tests", "length_m", "linear_density_kg_m", "elements",
                     "ea_n", "gravity_m_s2", "solves", "solve_time_s"):
            assert getattr(g, attr) == getattr(f, attr), attr
    # Different results are not equal, and a broken state is a ValueError.
    assert results[0] != results[1] and results[0] != results[2]
    assert results[0] != "EI"
    with pytest.raises(ValueError, match="cannot restore"):
        ancf.FlexuralResult._from_state("{}")


def test_chambers_results_pickle_exactly():
    results = [
        chambers(),
        chambers(torque_from="model", elements=6, ea_n=3e4),
        chambers(degree=2),
        chambers(torque_from="model", units_checked=True),
    ]
    for f in results:
        g = pickle.loads(pickle.dumps(f))
        assert type(g) is ancf.ChambersResult
        assert g == f
        assert g.to_dict() == f.to_dict()
        assert repr(g) == repr(f)
        assert g.toml_section(elements=6) == f.toml_section(elements=6)
        for attr in ("chamber_coefficients_m3", "chamber_quadratic_m3_per_kpa",
                     "chamber_cubic_m3_per_kpa2", "chambers", "r_squared", "std_error_m3",
                     "ci95_m3", "points", "rms_residual_deg", "max_residual_deg",
                     "rms_residual_n_m", "intercept_n_m", "chamber", "pressure_kpa",
                     "angle_deg", "fitted_angle_deg", "residuals_deg"):
            assert np.array_equal(getattr(g, attr), getattr(f, attr), equal_nan=True), attr
        assert g.with_intercept == f.with_intercept
        assert (g.degree, g.ei_n_m2, g.length_m) == (f.degree, f.ei_n_m2, f.length_m)
    assert results[0] != results[1] and results[0] != results[2]
    with pytest.raises(ValueError, match="cannot restore"):
        ancf.ChambersResult._from_state('{"chamber": []}')


def test_calibration_results_pickle_exactly(robot, repo):
    results = [
        ancf.calibrate(robot, str(repo / POSES), ["ei", "chambers", "density"], holdout=0.25,
                       seed=3),
        ancf.calibrate(robot, str(repo / POSES), "base-angle", loss="huber", threads=1),
    ]
    for r in results:
        g = pickle.loads(pickle.dumps(r))
        assert type(g) is ancf.CalibrationResult
        assert g == r
        # Everything, the wall time included, comes back as it was.
        assert g.to_dict() == r.to_dict()
        assert repr(g) == repr(r)
        assert g.robot_toml() == r.robot_toml()
        assert np.array_equal(g.correlation, r.correlation, equal_nan=True)
        for attr in ("robot_label", "data", "fit", "loss", "rows", "fitted_poses", "parameters",
                     "frame", "condition_number", "residual_std_m", "dof", "warnings",
                     "start_residuals", "residuals", "holdout", "left_out", "unused_columns",
                     "solver"):
            assert getattr(g, attr) == getattr(r, attr), attr
        # The fitted robot is the same robot: the same equilibrium bit for bit.
        a = r.robot.forward(pressures_kpa=[100, -50], payload_kg=0.02)
        b = g.robot.forward(pressures_kpa=[100, -50], payload_kg=0.02)
        assert np.array_equal(a.nodes, b.nodes)
    assert results[0].holdout is not None
    assert results[0] != results[1]
    with pytest.raises(ValueError, match="cannot restore"):
        ancf.CalibrationResult._from_state("[]")


def test_live_objects_refuse_pickling_saying_why(robot):
    with ancf.Rig.mock() as rig:
        live = [(robot.tracker(), "Tracker"), (ancf.Controller(robot), "Controller"),
                (rig, "Rig")]
        for obj, name in live:
            with pytest.raises(TypeError) as e:
                pickle.dumps(obj)
            msg = str(e.value)
            assert f"cannot pickle ancf.{name}" in msg, msg
            assert "live state" in msg or "open session" in msg, msg
            assert "\n" not in msg, msg
    assert "pickle" in ancf.Tracker.__doc__ and "live state" in ancf.Tracker.__doc__


def test_identify_reprs_count_tests():
    one = ancf.identify_flexural(L, 0.5, 0.05, -0.0447)
    assert "1 test," in repr(one) and "(s)" not in repr(one), repr(one)
    assert "3 tests," in repr(flexural()), repr(flexural())
    assert "8 tests>" in repr(chambers()), repr(chambers())
