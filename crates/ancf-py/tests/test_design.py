"""The design tools: Robot.workspace (as `ancf workspace`) and identify_flexural /
identify_chambers (as `ancf identify`). Results equal the CLI's JSON bit for bit, bad data
raise ValueError with the Rust message, arrays have the documented shapes, and
identification recovers parameters synthesised with `robot.forward`."""

import _thread
import ast
import math
import threading
import time

import numpy as np
import pytest

import ancf
from conftest import REPO

L = 0.1528
SECTION = {"length_m": L, "elements": 4, "ei_n_m2": 0.0184, "linear_density_kg_m": 0.5,
           "chamber_coefficients_m3": [1.23e-6, -1.36e-6], "max_pressure_kpa": 200}


def f64(a, shape):
    assert isinstance(a, np.ndarray), type(a)
    assert a.dtype == np.float64, a.dtype
    assert a.shape == shape, a.shape
    return a


def i64(a, shape):
    assert isinstance(a, np.ndarray) and a.dtype == np.int64 and a.shape == shape, (a.dtype, a.shape)
    return a


def rig(ei=0.0184, elements=4, gravity=9.81, **extra):
    """A one-section robot clamped horizontally: the flexural rig as a robot."""
    return ancf.Robot.from_dict({"gravity_m_s2": gravity, "base": {"angle_deg": 0},
                                 "section": [dict(SECTION, ei_n_m2=ei, elements=elements, **extra)]})


def csv(path, header, rows):
    path.write_text(header + "\n" + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    return path


def report(results):
    """The object of `ancf workspace --json` from Robot.workspace's results."""
    return {"results": [r.to_dict() for r in results], "estimator": results[0].estimator}


# ---------------------------------------------------------------------------------------
# Workspace


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        (dict(payload_kg=[0.0, 0.03], samples=2000), ["--payload-kg", "0,0.03", "--samples", "2000"]),
        (dict(payload_kg=[0.0, 0.06], base_angle_deg=0, samples=1500, seed=7),
         ["--payload-kg", "0,0.06", "--base-angle-deg", "0", "--samples", "1500", "--seed", "7"]),
        (dict(payload_kg=[0.02], samples=2000, estimator="points", cell_mm=3.0),
         ["--payload-kg", "0.02", "--samples", "2000", "--estimator", "points", "--cell-mm", "3"]),
        (dict(payload_kg=[0.0, 0.03], samples=1000, warm_start=True, threads=1),
         ["--payload-kg", "0,0.03", "--samples", "1000", "--warm-start", "--threads", "1"]),
    ],
)
def test_workspace_equals_cli_json(robot, cli, kwargs, flags):
    expected = cli.json("workspace", *flags, "--json")
    results = robot.workspace(**kwargs)
    assert report(results) == expected
    for r, e in zip(results, expected["results"]):
        assert r.boundary_m.tolist() == e["boundary_m"]
        assert (r.area_m2, r.reduction_pct, r.samples, r.failed) == (
            e["area_m2"], e["reduction_pct"], e["samples"], e["failed"])


def test_workspace_of_a_robot_file_equals_cli(cli, tmp_path):
    # Three sections, one of them single-chamber, with a base offset.
    single = dict(SECTION, length_m=0.1, elements=3, chamber_coefficients_m3=[1.4e-6], max_pressure_kpa=150)
    robot = ancf.Robot.from_dict({"base": {"angle_deg": -90, "offset_m": 0.01},
                                  "section": [SECTION, dict(SECTION, elements=3), single]})
    path = tmp_path / "robot.toml"
    path.write_text(robot.to_toml())
    expected = cli.json("workspace", "--robot", path, "--samples", "1200", "--payload-kg", "0.01", "--json")
    r = robot.workspace(0.01, samples=1200, return_samples=True)
    assert report([r]) == expected
    assert (r.pressures_kpa[:, 2] >= 0).all() and (r.pressures_kpa[:, 2] < 150).all()


def test_workspace_results_have_the_documented_shapes(robot):
    r = robot.workspace(0.03, samples=1000, return_samples=True)
    assert isinstance(r, ancf.WorkspaceResult)
    k = len(r.boundary_m)
    assert k > 10
    f64(r.boundary_m, (k, 2))
    tips = f64(r.tips_m, (1000, 2))
    p = f64(r.pressures_kpa, (1000, 2))
    assert r.samples == 1000 and r.reached + r.failed == 1000
    assert np.isnan(tips[:, 0]).sum() == r.failed
    assert (np.abs(p) <= 200).all() and (p < 0).any() and (p > 0).any()
    assert r.payload_kg == 0.03 and r.reduction_pct == 0.0 and r.base_angle_deg == -90.0
    assert r.seed == 1 and r.threads >= 1 and r.patches >= 1 and r.off_grid == 0
    assert r.cell_m == pytest.approx(robot.length_m / 300, rel=1e-12)
    assert r.occupied_cells * r.cell_m ** 2 <= r.area_m2 + 1e-15
    assert 0 < r.area_m2 < math.pi * robot.length_m ** 2
    assert r.estimator.startswith("occupancy grid of 1.019 mm cells")
    assert r.robot == robot and r.solve_time_s > 0 and r.iterations > 0
    assert r.boundary_m is r.boundary_m and r.tips_m is r.tips_m
    # "untrusted_because" only when the area cannot be trusted (too few samples).
    assert set(r.to_dict()) - {"untrusted_because"} == {
        "payload_kg", "area_m2", "reduction_pct", "samples", "failed", "snapped", "trusted",
        "boundary_m"}
    assert "cm²" in repr(r)
    # Without return_samples: no sample arrays, the same numbers.
    lean = robot.workspace(0.03, samples=1000)
    assert lean.tips_m is None and lean.pressures_kpa is None
    assert lean.to_dict() == r.to_dict()
    # The tips are the forward solutions of the pressures.
    i = int(np.flatnonzero(~np.isnan(tips[:, 0]))[0])
    f = robot.forward(pressures_kpa=p[i], payload_kg=0.03)
    assert f.tip_m.tolist() == tips[i].tolist()


@pytest.mark.parametrize("payload", [[0.0, 0.03], (0.0, 0.03), np.array([0.0, 0.03])])
def test_a_sequence_of_payloads_gives_a_list(robot, payload):
    rs = robot.workspace(payload, samples=500)
    assert isinstance(rs, list) and [r.payload_kg for r in rs] == [0.0, 0.03]
    assert rs[0].reduction_pct == 0.0
    assert rs[1].reduction_pct == pytest.approx(100 * (1 - rs[1].area_m2 / rs[0].area_m2), rel=1e-12)
    assert rs[1].to_dict() == robot.workspace([0.03], samples=500)[0].to_dict() | {"reduction_pct": rs[1].reduction_pct}


@pytest.mark.parametrize("payload", [0.03, 0, np.float64(0.03), np.array(0.03)])
def test_one_payload_gives_one_result(robot, payload):
    r = robot.workspace(payload, samples=300)
    assert isinstance(r, ancf.WorkspaceResult) and r.payload_kg == float(payload)
    assert isinstance(robot.workspace(samples=300), ancf.WorkspaceResult)


def test_workspace_does_not_depend_on_the_thread_count(robot):
    one = robot.workspace(0.03, samples=1500, threads=1)
    two = robot.workspace(0.03, samples=1500, threads=2)
    assert one.threads == 1 and one.to_dict() == two.to_dict()
    assert robot.workspace(0.03, samples=1500, seed=2).to_dict() != one.to_dict()


def test_workspace_releases_the_gil(robot):
    span = {}
    done = threading.Event()

    def work():
        span["enter"] = time.perf_counter()
        robot.workspace(0.03, samples=6000, threads=1)
        span["exit"] = time.perf_counter()
        done.set()

    t = threading.Thread(target=work)
    stamps = []
    t.start()
    while not done.is_set():
        stamps.append(time.perf_counter())
    t.join()
    inside = sum(span["enter"] < s < span["exit"] for s in stamps)
    assert inside > 100, f"{inside} steps of this thread during the workspace"


def test_ctrl_c_stops_the_workspace(robot):
    # The timer starts inside `pytest.raises`: under heavy load an interrupt delivered
    # before the block was entered would escape it and fail the test for the wrong reason.
    timer = threading.Timer(0.1, _thread.interrupt_main)
    t0 = time.perf_counter()
    try:
        with pytest.raises(KeyboardInterrupt):
            timer.start()
            robot.workspace(samples=5_000_000)  # minutes, were it not stopped
    finally:
        timer.cancel()
    assert time.perf_counter() - t0 < 10


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(samples=0), "samples must be at least 1"),
        (dict(samples=-5), "samples must be at least 1"),
        (dict(seed=-1), "seed must be a whole number"),
        (dict(seed=2 ** 64), "seed must be a whole number"),
        (dict(threads=0), "threads must be at least 1"),
        (dict(estimator="grid"), 'estimator must be "cells" or "points"'),
        (dict(cell_mm=-1.0), r"cell_mm must be a positive size \(got -1"),
        (dict(cell_mm=float("nan")), "cell_mm must be a positive size"),
        (dict(cell_mm=1e-5), "must be positive, finite and not below 1e-4 of the robot's length"),
        (dict(payload_kg=-0.1), "payload_kg must be a finite mass, not negative"),
        (dict(payload_kg=[0.0, float("nan")]), "payload 1: payload_kg must be a finite mass"),
        (dict(payload_kg=[]), "give at least one payload"),
        (dict(payload_kg="heavy"), "payload_kg must be a 1-D sequence"),
        (dict(base_angle_deg=float("inf")), "base_angle_deg must be finite"),
    ],
)
def test_workspace_bad_input_is_a_value_error(robot, kwargs, match):
    with pytest.raises(ValueError, match=match):
        robot.workspace(**{"samples": 200, **kwargs})


def test_workspace_argument_types(robot):
    # A wrong-typed number is bad input (ValueError, naming the argument), as documented.
    with pytest.raises(ValueError, match="samples"):
        robot.workspace(samples="many")
    with pytest.raises(TypeError):
        robot.workspace(0.0, None, 200, 1, "cells", None, None, False)  # keyword-only flags


# ---------------------------------------------------------------------------------------
# Flexural rigidity


def test_flexural_single_test_equals_cli_json(cli):
    expected = cli.json("identify", "flexural", "--length-m", L, "--linear-density-kg-m", 0.5,
                        "--tip-mass-kg", 0.05, "--deflection-m=-0.05", "--json")
    fit = ancf.identify_flexural(L, 0.5, 0.05, -0.05)
    assert fit.to_dict() == expected
    assert fit.ei_n_m2 == expected["ei_n_m2"] and fit.residual_m == expected["residual_m"]
    assert fit.std_error_n_m2 is None and fit.ci95_n_m2 is None and fit.n_tests == 1
    assert fit.ei_per_mm_n_m2 == expected["ei_per_mm_n_m2"]


def test_flexural_least_squares_equals_cli_json(cli, tmp_path):
    robot = rig(elements=6, ea_n=3e4)
    masses = [0.0, 0.02, 0.05, 0.1]
    noise = [3e-4, -2e-4, 1e-4, -4e-4]
    ys = [robot.forward(torques_n_m=[0.0], payload_kg=m).tip_m[1] + e for m, e in zip(masses, noise)]
    path = csv(tmp_path / "loading.csv", "tip_mass_kg,deflection_m", zip(masses, ys))
    args = ["identify", "flexural", "--length-m", L, "--linear-density-kg-m", 0.5, "--tests", path,
            "--elements", 6, "--ea-n", 3e4]
    expected = cli.json(*args, "--json")
    fit = ancf.identify_flexural(L, 0.5, masses, np.array(ys), elements=6, ea_n=3e4)
    assert fit.to_dict() == expected
    lo, hi = fit.ci95_n_m2
    assert [lo, hi] == expected["ci95_n_m2"] and lo < fit.ei_n_m2 < hi
    assert fit.std_error_n_m2 == expected["std_error_n_m2"] > 0
    assert abs(fit.ei_n_m2 / 0.0184 - 1) < 0.05
    # The robot-file snippet, with and without chamber coefficients.
    assert fit.toml_section() == cli(*args, "--toml").stdout
    assert fit.toml_section([1.2e-6, -1.3e-6]) == cli(*args, "--toml", "--chamber-coefficients-m3=1.2e-6,-1.3e-6").stdout
    section = ancf.Robot.from_toml_str(fit.toml_section([1.2e-6, -1.3e-6])).to_dict()["section"][0]
    assert section["ei_n_m2"] == fit.ei_n_m2 and section["ea_n"] == 3e4


def test_flexural_result_has_the_documented_shapes():
    masses = np.array([0.02, 0.05, 0.1])
    ys = np.array([-0.02, -0.04, -0.065])
    fit = ancf.identify_flexural(L, 0.5, masses, ys)
    for name in ("tip_mass_kg", "deflection_m", "model_deflection_m", "residuals_m"):
        f64(getattr(fit, name), (3,))
    assert fit.tip_mass_kg.tolist() == masses.tolist() and fit.deflection_m.tolist() == ys.tolist()
    assert fit.residuals_m.tolist() == (fit.model_deflection_m - ys).tolist()
    assert fit.residual_m == pytest.approx(np.sqrt(np.mean(fit.residuals_m ** 2)), rel=1e-9)
    assert fit.max_residual_m == pytest.approx(np.abs(fit.residuals_m).max(), rel=1e-9)
    assert isinstance(fit.ci95_n_m2, tuple) and isinstance(fit.std_error_n_m2, float)
    assert (fit.length_m, fit.linear_density_kg_m, fit.elements, fit.ea_n, fit.gravity_m_s2) == (L, 0.5, 4, None, 9.81)
    assert fit.n_tests == 3 and fit.solves > 10 and fit.solve_time_s > 0
    assert "EI = " in repr(fit)


@pytest.mark.parametrize("elements", [4, 7])
def test_flexural_recovers_the_ei_of_a_forward_solve(elements):
    robot = rig(ei=0.0231, elements=elements)
    y = robot.forward(torques_n_m=[0.0], payload_kg=0.05).tip_m[1]
    fit = ancf.identify_flexural(L, 0.5, 0.05, y, elements=elements)
    assert abs(fit.ei_n_m2 / 0.0231 - 1) < 1e-6, fit.ei_n_m2
    assert abs(fit.residual_m) < 1e-12
    # Several exact tests: the least-squares answer is the same EI, its error ~0.
    masses = [0.0, 0.03, 0.08]
    ys = [robot.forward(torques_n_m=[0.0], payload_kg=m).tip_m[1] for m in masses]
    fit = ancf.identify_flexural(L, 0.5, masses, ys, elements=elements)
    assert abs(fit.ei_n_m2 / 0.0231 - 1) < 1e-6
    assert fit.std_error_n_m2 < 1e-6 * fit.ei_n_m2


def test_flexural_recovers_the_ei_with_another_gravity_and_axial_rigidity():
    robot = rig(ei=0.015, gravity=9.0, ea_n=2e4)
    y = robot.forward(torques_n_m=[0.0], payload_kg=0.04).tip_m[1]
    fit = ancf.identify_flexural(L, 0.5, 0.04, y, ea_n=2e4, gravity_m_s2=9.0)
    assert abs(fit.ei_n_m2 / 0.015 - 1) < 1e-6


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((L, 0.5, [], []), {}, r"0 loading tests given, at least 1 needed"),
        ((L, 0.5, 0.05, 0.01), {}, "row 1: deflection_m = 0.01 is impossible for any positive EI: gravity deflects the tip downwards"),
        ((L, 0.5, 0.05, -0.2), {}, "impossible for any positive EI: even with EI → 0"),
        ((L, 0.5, 0.05, -50.0), {}, "deflection_m = -50 looks like millimetres"),
        ((L, 0.5, [0.02, 0.05], [-0.03, -0.02]), {}, "rows 1 and 2: the heavier tip mass deflected the section less"),
        ((L, 0.5, [0.02, 0.05], [-0.03]), {}, "tip_mass_kg and deflection_m must have the same length"),
        ((L, 0.5, -0.05, -0.03), {}, "tip_mass_kg = -0.05 is negative"),
        ((L, 0.5, float("nan"), -0.03), {}, "tip_mass_kg is not a finite number"),
        ((L, 0.0, 0.0, -0.03), {}, "a weightless section without a tip mass does not deflect"),
        ((-1.0, 0.5, 0.05, -0.03), {}, "length_m must be a positive, finite length"),
        ((L, 0.5, 0.05, -0.03), dict(elements=0), "elements must be at least 1"),
        ((L, 0.5, 0.05, -0.03), dict(elements=-2), "elements must be at least 1"),
        ((L, 0.5, 0.05, -0.03), dict(elements=100), "nodes"),
        ((L, 0.5, 0.05, -0.03), dict(ea_n=-1.0), "ea_n must be positive and finite"),
        ((L, 0.5, "heavy", -0.03), {}, "tip_mass_kg must be a 1-D sequence"),
    ],
)
def test_flexural_bad_data_is_a_value_error(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        ancf.identify_flexural(*args, **kwargs)


def test_flexural_messages_are_the_clis(cli):
    p = cli("identify", "flexural", "--length-m", L, "--linear-density-kg-m", 0.5, "--tip-mass-kg", 0.05,
            "--deflection-m", 0.01, ok=False)
    assert p.returncode != 0
    with pytest.raises(ValueError) as e:
        ancf.identify_flexural(L, 0.5, 0.05, 0.01)
    assert p.stderr.strip() == f"error: {e.value}"


def test_flexural_snippet_arguments():
    fit = ancf.identify_flexural(L, 0.5, 0.05, -0.05)
    assert "# Placeholder" in fit.toml_section()
    assert "chamber_coefficients_m3 = [1.2e-6]\n" in fit.toml_section([1.2e-6])
    with pytest.raises(ValueError, match="takes 1 or 2 finite values"):
        fit.toml_section([1e-6, -1e-6, 1e-6])
    with pytest.raises(ValueError, match="takes 1 or 2 finite values"):
        fit.toml_section([float("nan")])


# ---------------------------------------------------------------------------------------
# Chamber coefficients

BENDING = [  # chamber, pressure_kpa, angle_deg: a noisy bench set
    (1, 40, 17.9), (1, 80, 36.8), (1, 120, 54.9), (1, 160, 74.2),
    (2, 40, -20.6), (2, 80, -41.3), (2, 120, -60.2), (2, 160, -82.4),
]


def test_chambers_equal_cli_json(cli, tmp_path):
    path = csv(tmp_path / "bending.csv", "chamber,pressure_kpa,angle_deg", BENDING)
    args = ["identify", "chambers", "--ei-n-m2", 0.0231, "--length-m", L, "--data", path]
    expected = cli.json(*args, "--json")
    c, p, a = np.array(BENDING).T
    fit = ancf.identify_chambers(0.0231, L, c.astype(int), p, a)
    assert fit.to_dict() == expected
    assert fit.chamber_coefficients_m3.tolist() == expected["chamber_coefficients_m3"]
    assert fit.r_squared.tolist() == expected["r_squared"]
    assert fit.with_intercept == expected["with_intercept"]
    assert fit.residuals_deg.tolist() == [r["residual_deg"] for r in expected["residuals"]]
    assert fit.toml_section() == cli(*args, "--toml").stdout
    assert fit.toml_section(0.4, elements=6, max_pressure_kpa=150) == cli(
        *args, "--toml", "--linear-density-kg-m", 0.4, "--elements", 6, "--max-pressure-kpa", 150).stdout
    s = ancf.Robot.from_toml_str(fit.toml_section(0.4)).to_dict()["section"][0]["chamber_coefficients_m3"]
    assert s == fit.chamber_coefficients_m3.tolist()


def test_chambers_model_torques_equal_cli_json(cli, tmp_path):
    path = csv(tmp_path / "bending.csv", "chamber,pressure_kpa,angle_deg", BENDING)
    args = ["identify", "chambers", "--ei-n-m2", 0.0231, "--length-m", L, "--data", path,
            "--torque-from", "model", "--elements", 6]
    expected = cli.json(*args, "--json")
    c, p, a = np.array(BENDING).T
    fit = ancf.identify_chambers(0.0231, L, c.astype(int), p, a, torque_from="model", elements=6)
    got = fit.to_dict()
    # The CLI's --elements also sets its snippet's element count; in Python that is
    # toml_section(elements=...).
    assert got.pop("toml_section") != expected["toml_section"]
    assert fit.toml_section(elements=6) == expected.pop("toml_section")
    assert got == expected
    arc = ancf.identify_chambers(0.0231, L, c.astype(int), p, a)
    assert fit.chamber_coefficients_m3.tolist() != arc.chamber_coefficients_m3.tolist()
    with pytest.raises(ValueError, match="torque_from"):
        ancf.identify_chambers(0.0231, L, c.astype(int), p, a, torque_from="exact")


def test_chambers_result_has_the_documented_shapes():
    c, p, a = (list(x) for x in zip(*BENDING))
    fit = ancf.identify_chambers(0.0231, L, c, p, a)
    s = f64(fit.chamber_coefficients_m3, (2,))
    assert s[0] > 0 > s[1]
    i64(fit.chambers, (2,))
    assert fit.chambers.tolist() == [1, 2] and fit.points.tolist() == [4, 4]
    i64(fit.points, (2,))
    for name in ("r_squared", "std_error_m3", "rms_residual_deg", "max_residual_deg", "rms_residual_n_m", "intercept_n_m"):
        f64(getattr(fit, name), (2,))
    ci = f64(fit.ci95_m3, (2, 2))
    assert (ci[:, 0] < s).all() and (s < ci[:, 1]).all()
    assert (fit.r_squared > 0.99).all() and (fit.r_squared <= 1).all()
    i64(fit.chamber, (8,))
    for name in ("pressure_kpa", "angle_deg", "fitted_angle_deg", "residuals_deg"):
        f64(getattr(fit, name), (8,))
    assert fit.residuals_deg.tolist() == (fit.angle_deg - fit.fitted_angle_deg).tolist()
    assert fit.intercept_n_m.tolist() == [w["intercept_n_m"] for w in fit.with_intercept]
    assert (fit.ei_n_m2, fit.length_m) == (0.0231, L)
    # One chamber only (a single-chamber section), and a chamber without an intercept fit.
    one = ancf.identify_chambers(0.0231, L, [1, 1], [100, 100], [45.0, 46.0])
    assert one.chambers.tolist() == [1] and one.with_intercept == [None]
    assert np.isnan(one.intercept_n_m[0])
    assert "m³" in repr(one)


def test_chambers_recover_the_coefficients_of_forward_solves():
    ei = 0.0231
    # Gravity off (a horizontal plane): the tip angle is the bending angle.
    robot = rig(ei=ei, elements=16, gravity=0.0)
    c, p, a = [], [], []
    for kpa in (50, 100, 150, -50, -100, -150):
        c.append(1 if kpa > 0 else 2)
        p.append(abs(kpa))
        a.append(math.degrees(robot.forward(pressures_kpa=[kpa]).tip_angle_rad))
    s = ancf.identify_chambers(ei, L, c, p, a).chamber_coefficients_m3
    # M = EI θ / L is the continuum's constant curvature; the ANCF elements bend within
    # ~1e-5 of it under a pure moment with 16 elements.
    assert s / np.array([1.23e-6, -1.36e-6]) == pytest.approx([1, 1], abs=5e-5)
    # Angles of exactly constant curvature: the coefficients come back to rounding.
    exact = [math.degrees(sj * kpa * 1e3 * L / ei) for sj, kpa in zip([1.23e-6] * 3 + [-1.36e-6] * 3, p)]
    fit = ancf.identify_chambers(ei, L, c, p, exact)
    assert fit.chamber_coefficients_m3 / np.array([1.23e-6, -1.36e-6]) == pytest.approx([1, 1], abs=1e-12)
    assert fit.r_squared.tolist() == pytest.approx([1, 1], abs=1e-12)


@pytest.mark.parametrize(
    "args, match",
    [
        (([1], [50], [20.0]), r"chamber 1: 1 bending test given, at least 2 needed"),
        (([1, 1, 2], [50, 100, 50], [20.0, 40.0, -20.0]), r"chamber 2: 1 bending test given, at least 2 needed"),
        (([2, 2], [50, 100], [-20.0, -40.0]), r"chamber 1: 0 bending tests given"),
        (([1, 1], [50e3, 100e3], [20.0, 40.0]), "row 1: pressure_kpa = 50000 looks like pascals"),
        (([1, 1], [50, 100], [0.35, 0.7]), "angle_deg .* looks like radians"),
        (([1, 3], [50, 100], [20.0, 40.0]), "row 2: chamber 3 does not exist"),
        (([1, 1.5], [50, 100], [20.0, 40.0]), "row 2: chamber 1.5 is not a chamber number"),
        (([1, 1], [50, 100], [-20.0, -40.0]), "chamber 1: the fitted coefficient .* has the wrong sign"),
        (([1, 1], [50, -100], [20.0, 40.0]), "row 2: pressure_kpa = -100 is negative"),
        (([1, 1], [50, 100], [20.0]), "chamber, pressure_kpa and angle_deg must have the same length"),
        (([1, 1], [50, 100], [20.0, float("nan")]), "row 2: angle_deg is not a finite number"),
        (([1, 1], [0, 0], [20.0, 40.0]), "only tested at zero pressure"),
    ],
)
def test_chambers_bad_data_is_a_value_error(args, match):
    with pytest.raises(ValueError, match=match):
        ancf.identify_chambers(0.0231, L, *args)


def test_chambers_bad_parameters_are_value_errors():
    c, p, a = (list(x) for x in zip(*BENDING))
    with pytest.raises(ValueError, match="ei_n_m2 must be positive and finite"):
        ancf.identify_chambers(0.0, L, c, p, a)
    with pytest.raises(ValueError, match="length_m must be a positive, finite length"):
        ancf.identify_chambers(0.0231, float("nan"), c, p, a)
    fit = ancf.identify_chambers(0.0231, L, c, p, a)
    with pytest.raises(ValueError, match="linear_density_kg_m must be finite and not negative"):
        fit.toml_section(-0.5)
    with pytest.raises(ValueError, match="elements must be at least 1"):
        fit.toml_section(elements=0)


# ---------------------------------------------------------------------------------------
# Stubs


def test_the_stubs_name_what_the_module_has():
    tree = ast.parse((REPO / "crates" / "ancf-py" / "python" / "ancf" / "_ancf.pyi").read_text())
    stub_all = next(ast.literal_eval(n.value) for n in tree.body
                    if isinstance(n, ast.Assign) and n.targets[0].id == "__all__")
    assert sorted(stub_all) == sorted(ancf.__all__)
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            assert callable(getattr(ancf, node.name)), node.name
        if isinstance(node, ast.ClassDef):
            cls = getattr(ancf, node.name)
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    assert hasattr(cls, item.name), f"{node.name}.{item.name}"


def test_signatures_show_their_defaults(robot):
    import inspect

    assert "gravity_m_s2=9.81" in str(inspect.signature(ancf.identify_flexural))
    assert str(inspect.signature(robot.workspace)).startswith("(payload_kg=0.0, base_angle_deg=None, samples=20000, seed=1")
    fit = ancf.identify_chambers(0.0231, L, [1, 1], [50, 100], [20.0, 41.0])
    assert str(inspect.signature(fit.toml_section)) == "(linear_density_kg_m=None, elements=4, max_pressure_kpa=200.0)"
    assert str(inspect.signature(robot.track)).startswith("(targets_m, payload_kg=0.0,")
