"""Golden results: every public attribute of the Python results on fixed cases.

The files in tests/golden/python/ were recorded before the report layer refactor, so this
test proves that it changed no Python result. Timing (names and keys ending in ``_s``,
``_us``, ``_ms``) is left out. A deliberate change re-records them:
``ANCF_GOLDEN_RECORD=1 bash scripts/test-python.sh``; the diff is then part of the change.
"""

import json
import os

import numpy as np
import pytest

import ancf

from conftest import REPO, circle

GOLDEN = REPO / "tests" / "golden" / "python"
DATA = REPO / "tests" / "golden" / "data"


def timing(name):
    return name.endswith(("_s", "_us", "_ms"))


def plain(v):
    """A JSON-able value with floats kept exactly (json writes repr, which round-trips)."""
    if isinstance(v, np.ndarray):
        return {"dtype": str(v.dtype), "shape": list(v.shape), "values": plain(v.tolist())}
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return plain(v.item())
    if isinstance(v, float):
        return v if np.isfinite(v) else repr(v)
    if isinstance(v, dict):
        return {str(k): plain(x) for k, x in v.items() if not timing(str(k))}
    if isinstance(v, (list, tuple)):
        return [plain(x) for x in v]
    if isinstance(v, ancf.Robot):
        return {"robot": plain(v.to_dict())}
    if isinstance(v, ancf.ActuationJacobian):
        return attributes(v)
    if v is None or isinstance(v, (bool, int, str)):
        return v
    return attributes(v)


def attributes(obj):
    """Every public non-method attribute, and to_dict() where there is one."""
    out = {"type": type(obj).__name__}
    for name in sorted(dir(obj)):
        if name.startswith("_") or timing(name):
            continue
        v = getattr(obj, name)
        if callable(v):
            continue
        out[name] = plain(v)
    if hasattr(obj, "to_dict"):
        out["to_dict()"] = plain(obj.to_dict())
    if hasattr(obj, "toml_section"):
        out["toml_section()"] = obj.toml_section()
    return out


def cases():
    robot = ancf.Robot.paper()
    three = ancf.Robot.from_toml(REPO / "examples" / "robots" / "three-section.toml")
    horizontal = robot.with_base_angle_deg(0.0)
    f = robot.forward(pressures_kpa=[120, -80], payload_kg=0.03)
    yield "robot-paper", lambda: {"to_dict": robot.to_dict(), "to_toml": robot.to_toml()}
    yield "forward-pressures", lambda: f
    yield "forward-jacobian", lambda: f.actuation_jacobian()
    yield "forward-torques-horizontal", lambda: robot.forward(
        torques_n_m=[0.1, -0.05], payload_kg=0.02, base_angle_deg=0.0
    )
    yield "forward-warm", lambda: robot.forward(pressures_kpa=[121, -80], payload_kg=0.03, start=f)
    yield "forward-three-section", lambda: three.forward(pressures_kpa=[50, -50, 100])
    yield "forward-buckled-up", lambda: robot.forward(
        pressures_kpa=[0, 0], payload_kg=0.05, base_angle_deg=90.0
    )
    yield "inverse", lambda: robot.inverse([0.05, -0.28], payload_kg=0.03)
    yield "inverse-all", lambda: robot.inverse_all([0.05, -0.28], payload_kg=0.03)
    yield "inverse-three-section", lambda: three.inverse(
        [0.1, -0.38], target_angle_rad=-0.5
    )
    yield "track-circle-30g", lambda: robot.track(circle(), payload_kg=0.03)
    yield "track-circle-horizontal", lambda: robot.track(
        circle(r=0.03, centre=(0.25, -0.05)), payload_kg=0.0, base_angle_deg=0.0
    )
    yield "track-per-point-payload", lambda: robot.track(
        circle(m=12), payload_kg=np.linspace(0.0, 0.03, 13)
    )

    def tracker_twice():
        t = robot.tracker()
        first = t.track(circle(), payload_kg=0.03)
        second = t.track(circle(), payload_kg=0.03)
        return {"first": first, "second": second, "last": t.last}

    yield "tracker-laps", tracker_twice
    yield "jacobian-horizontal", lambda: horizontal.actuation_jacobian(
        pressures_kpa=[100, 50], payload_kg=0.03
    )
    yield "workspace", lambda: robot.workspace([0.0, 0.03], samples=600, threads=2)
    yield "workspace-points-samples", lambda: horizontal.workspace(
        0.03, samples=300, estimator="points", threads=1, return_samples=True
    )
    yield "identify-flexural-one", lambda: ancf.identify_flexural(
        0.1528, 0.5, tip_mass_kg=0.05, deflection_m=-0.0447
    )
    yield "identify-flexural-tests", lambda: ancf.identify_flexural(
        0.1528, 0.5, tip_mass_kg=[0.02, 0.03, 0.05], deflection_m=[-0.0212, -0.0301, -0.0447]
    )

    def bending():
        rows = [
            line.split(",")
            for line in (DATA / "bending.csv").read_text().splitlines()
            if line and not line.startswith("#") and not line.startswith("chamber")
        ]
        return (
            [int(r[0]) for r in rows],
            [float(r[1]) for r in rows],
            [float(r[2]) for r in rows],
        )

    def chambers(**kw):
        c, p, a = bending()
        return ancf.identify_chambers(
            0.0184, 0.1528, chamber=c, pressure_kpa=p, angle_deg=a, **kw
        )

    yield "identify-chambers-arc", lambda: chambers()
    yield "identify-chambers-model", lambda: chambers(torque_from="model")


CASES = list(cases())


@pytest.mark.parametrize("name,make", CASES, ids=[c[0] for c in CASES])
def test_matches_recording(name, make):
    try:
        value = plain(make())
    except (ancf.AncfError, ValueError) as e:  # an error is a result too
        value = {"raises": type(e).__name__, "message": str(e)}
    got = json.dumps(value, indent=1, sort_keys=False) + "\n"
    path = GOLDEN / f"{name}.json"
    if os.environ.get("ANCF_GOLDEN_RECORD"):
        GOLDEN.mkdir(parents=True, exist_ok=True)
        path.write_text(got)
        return
    assert path.exists(), f"{path} missing (record with ANCF_GOLDEN_RECORD=1)"
    want = path.read_text()
    if got != want:
        g, w = got.splitlines(), want.splitlines()
        i = next((k for k, (a, b) in enumerate(zip(g, w)) if a != b), min(len(g), len(w)))
        pytest.fail(
            f"{name}: first difference at line {i + 1}:\n"
            f"  recorded: {w[i] if i < len(w) else '(end)'}\n"
            f"  now:      {g[i] if i < len(g) else '(end)'}"
        )
