"""Bad input raises ValueError; solver outcomes raise AncfError subclasses with the Rust
message."""

import numpy as np
import pytest

import ancf
from conftest import circle


def test_exception_hierarchy():
    assert issubclass(ancf.AncfError, RuntimeError)
    assert issubclass(ancf.ConvergenceError, ancf.AncfError)
    assert issubclass(ancf.UnreachableError, ancf.AncfError)
    assert not issubclass(ancf.UnreachableError, ancf.ConvergenceError)
    assert ancf.UnreachableError.__module__ == "ancf"


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(pressures_kpa=[250, 0]), r"section 1: \|250 kPa\| exceeds the section's limit of 200 kPa"),
        (dict(pressures_kpa=[0, -200.5]), "section 2: .*exceeds"),
        (dict(pressures_kpa=[np.nan, 0]), "section 1: the pressure is not a finite number"),
        (dict(pressures_kpa=[1.0]), "1 value given for a robot with 2 sections"),
        (dict(pressures_kpa=[1.0, 2.0, 3.0]), "3 values given"),
        (dict(torques_n_m=[0.1, np.inf]), "torques_n_m: section 2: inf is not a finite number"),
        (dict(torques_n_m=[0.1]), "torques_n_m: 1 value given"),
        (dict(), "exactly one of pressures_kpa and torques_n_m"),
        (dict(pressures_kpa=[1, 1], torques_n_m=[1, 1]), "exactly one"),
        (dict(pressures_kpa=[1, 1], payload_kg=-0.1), "payload_kg must be a finite mass"),
        (dict(pressures_kpa=[1, 1], payload_kg=float("nan")), "payload_kg"),
        (dict(pressures_kpa=[1, 1], base_angle_deg=float("inf")), "base_angle_deg must be finite"),
        (dict(pressures_kpa="abc"), "pressures_kpa must be a 1-D sequence of numbers"),
        (dict(pressures_kpa=[[1, 2], [3, 4]]), "pressures_kpa must be a 1-D"),
        (dict(pressures_kpa=[1, "x"]), "pressures_kpa"),
    ],
)
def test_forward_bad_input_is_a_value_error(robot, kwargs, match):
    with pytest.raises(ValueError, match=match):
        robot.forward(**kwargs)


def test_wrong_argument_types_are_value_errors(robot):
    # Documented as ValueError (bad input), naming the argument and its unit.
    with pytest.raises(ValueError, match="payload_kg .*kg"):
        robot.forward(pressures_kpa=[1, 1], payload_kg="heavy")


@pytest.mark.parametrize(
    "target, kwargs, match",
    [
        ([np.nan, -0.2], {}, "not a finite position"),
        ([0.1], {}, "target_m must hold 2 values"),
        ([0.1, -0.2, 0.0], {}, "target_m must hold 2 values"),
        ([0.1, -0.2], dict(target_angle_rad=0.3), "2-section robot takes tip positions only"),
        ([0.1, -0.2], dict(payload_kg=-1.0), "payload_kg"),
    ],
)
def test_inverse_bad_input_is_a_value_error(robot, target, kwargs, match):
    with pytest.raises(ValueError, match=match):
        robot.inverse(target, **kwargs)


def test_unreachable_targets_raise_unreachable_error(robot):
    with pytest.raises(ancf.UnreachableError, match="unreachable: no stable equilibrium"):
        robot.inverse([0.5, 0.5])
    # Also an AncfError and a RuntimeError, so broad handlers work.
    with pytest.raises(RuntimeError):
        robot.inverse([0.0, -0.1], payload_kg=0.03)


def test_a_fold_from_a_start_is_unreachable(robot):
    # From a 2 cm circle point at 30 g, straight to a point the branch does not reach.
    start = robot.inverse(circle(0.02)[0], 0.03)
    with pytest.raises(ancf.UnreachableError, match="branch ends|limit|unreachable"):
        robot.inverse([0.08, -0.30], 0.03, start=start)


def test_convergence_errors_carry_the_solver_message():
    # A soft, heavy robot pointing up under a large payload: no stable equilibrium continues
    # from the unloaded one without snapping more often than the solver allows, or Newton
    # runs out of iterations. Either way a ConvergenceError with the Rust message.
    soft = {"length_m": 0.3, "elements": 2, "ei_n_m2": 1e-4, "linear_density_kg_m": 2.0,
            "chamber_coefficients_m3": [1e-6, -1e-6], "max_pressure_kpa": 200}
    r = ancf.Robot.from_dict({"base": {"angle_deg": 90}, "section": [soft, soft]})
    with pytest.raises(ancf.ConvergenceError, match="forward solve failed: "):
        r.forward(pressures_kpa=[200, -200], payload_kg=50.0)


@pytest.mark.parametrize(
    "change, match",
    [
        (lambda d: d["section"][0].update(lenght_m=0.1), "unknown key `lenght_m`"),
        (lambda d: d.update(gravity=9.81), "unknown key `gravity`"),
        (lambda d: d["base"].update(angle_rad=0.0), "unknown key `angle_rad`"),
        (lambda d: d["section"][1].update(ei_n_m2=-1.0), "section 2: ei_n_m2"),
        (lambda d: d["section"][0].pop("elements"), "missing key `elements`"),
        (lambda d: d["section"][0].update(elements=0), "elements"),
        (lambda d: d["section"][0].update(elements=100), "nodes but the solver has room for 65"),
        (lambda d: d["section"][0].update(chamber_coefficients_m3=[1e-6, 1e-6]), "chamber 2 must have a negative"),
        (lambda d: d["section"][0].update(chamber_coefficients_m3=[1e-6, -1e-6, 1e-6]), "at most 2"),
        (lambda d: d["section"][0].update(length_m=float("nan")), "not a finite number"),
        (lambda d: d["section"][0].update(length_m="long"), "invalid type"),
        (lambda d: d.update(section=[]), "no section"),
    ],
)
def test_bad_robot_descriptions_are_value_errors(robot, change, match):
    d = robot.to_dict()
    change(d)
    with pytest.raises(ValueError, match=match):
        ancf.Robot.from_dict(d)


def test_bad_robot_files_are_value_errors(robot, tmp_path):
    with pytest.raises(ValueError, match=r"lenght_m"):
        ancf.Robot.from_toml_str(robot.to_toml() + "lenght_m = 3.0\n")
    with pytest.raises(ValueError, match="robot file"):
        ancf.Robot.from_toml_str("this is not toml")
    with pytest.raises(OSError, match="cannot read robot file"):
        ancf.Robot.from_toml(tmp_path / "missing.toml")


@pytest.mark.parametrize(
    "targets, kwargs, match",
    [
        (np.zeros((3, 3)), {}, r"targets_m must be an \(m, 2\) array"),
        (np.zeros(2), {}, r"targets_m must be an \(m, 2\)"),
        ([[0.1, np.nan]], {}, "point 0: target_m"),
        (circle()[:3], dict(payload_kg=[0.0, 0.1]), "2 payloads for 3 targets"),
        (circle()[:3], dict(payload_kg=[0.0, -0.1, 0.0]), "point 1: payload_kg"),
        (circle()[:3], dict(target_angles_rad=[0.0, 0.0, 0.0]), "2-section robot takes tip positions only"),
    ],
)
def test_track_bad_input_is_a_value_error(robot, targets, kwargs, match):
    with pytest.raises(ValueError, match=match):
        robot.track(targets, **kwargs)


def test_tracking_needs_two_or_three_sections():
    sec = {"length_m": 0.15, "elements": 4, "ei_n_m2": 0.02, "linear_density_kg_m": 0.5,
           "chamber_coefficients_m3": [1.2e-6, -1.3e-6], "max_pressure_kpa": 200}
    one = ancf.Robot.from_dict({"section": [sec]})
    with pytest.raises(ValueError, match="2-section robot .* or a 3-section"):
        one.track([[0.05, -0.1]])
    with pytest.raises(ValueError, match="not a square problem"):
        one.inverse([0.05, -0.1])
