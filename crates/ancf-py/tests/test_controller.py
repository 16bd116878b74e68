"""ancf.Controller against independent references: Robot.track's pressures (without
feedback, bit for bit), and a mismatched "real" arm (examples/robots/paper-softer.toml)
simulated with Robot.forward, whose tip the feedback must bring to the targets."""

import numpy as np
import pytest

import ancf

from conftest import REPO, circle


def test_feedforward_is_track_bit_for_bit(robot):
    pts = circle()
    c = ancf.Controller(robot, gain=None)
    got = np.array([c.target(p) for p in pts])
    want = robot.track(pts).pressures_kpa
    np.testing.assert_array_equal(got, want)
    assert c.status == "ok" and c.gain is None
    assert c.measured(pts[-1] + 0.001) is not None and c.last_correction == "idle"


def lap_errors(gain, laps=3, per_target=10):
    model = ancf.Robot.paper()
    real = ancf.Robot.from_toml(str(REPO / "examples/robots/paper-softer.toml"))
    c = ancf.Controller(model, gain=gain)
    errors = []
    start = None
    for _ in range(laps):
        for p in circle()[:-1]:
            cmd = c.target(p)
            for _ in range(per_target):
                f = real.forward(pressures_kpa=np.round(cmd, 1), start=start)
                start = f
                if gain is not None:
                    cmd = c.measured(f.tip_m)
            f = real.forward(pressures_kpa=np.round(cmd, 1), start=start)
            errors.append(np.hypot(*(f.tip_m - p)))
    return np.array(errors[-38:]), c


def test_feedback_brings_a_mismatched_arm_to_the_targets():
    ff, _ = lap_errors(None)
    fb, c = lap_errors(0.5)
    assert ff.mean() > 5e-3
    assert fb.mean() < 0.5e-3, fb.mean()
    assert c.corrections == 3 * 38 * 10 and c.corrections_held == 0
    assert c.offset_m.shape == (2,) and np.abs(c.offset_m).max() > 1e-3


def test_bad_input_and_limits(robot):
    with pytest.raises(ValueError, match="gain"):
        ancf.Controller(robot, gain=3.0)
    c = ancf.Controller(robot)
    with pytest.raises(ancf.UnreachableError, match="no earlier pressures"):
        c.target([0.5, 0.5])
    p = c.target([0.08, -0.27])
    held = c.target([0.5, 0.5])
    np.testing.assert_array_equal(held, p)
    assert c.status.startswith("unreachable: ") and c.status.endswith("holding the last pressures")
    c.target([0.08, -0.27])
    with pytest.raises(ValueError):
        c.measured([np.nan, 0.0])
    with pytest.raises(ValueError):
        c.target([0.1, 0.2, 0.3])
    # A correction past the limits is held (anti-windup): the command stays.
    before = c.pressures_kpa.copy()
    np.testing.assert_array_equal(c.measured([1.08, -0.27]), before)
    assert c.last_correction == "held" and c.corrections_held == 1


def test_with_the_mock_rig(robot):
    c = ancf.Controller(robot)
    with ancf.Rig.mock(robot) as rig:
        accepted = rig.set_pressures(c.target([0.08, -0.27]))
        np.testing.assert_allclose(accepted, c.pressures_kpa, atol=0.05)
