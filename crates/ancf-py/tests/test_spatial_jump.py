"""SpatialRobot.track reports branch jumps as the planar track does: the horizontal arm's
vertical circle (the core tests' arm) jumps at point 35 — status "branch-jump" with its
pressures and reason, counted in ``branch_jumps`` and ``to_dict()["summary"]`` — and a fresh
forward solve at the two neighbouring answers' pressures shows backbones centimetres apart
for targets 0.79 mm apart. The shipped circle has none."""

import math
import pathlib

import numpy as np

import ancf

REPO = pathlib.Path(__file__).resolve().parents[3]
H = math.sqrt(0.5)


def horizontal():
    text = f"dimensions = 3\n[base]\norientation_quaternion = [{H}, 0.0, {H}, 0.0]\noffset_m = 0.011\n"
    for ei, s in ((0.0231, 1.3e-6), (0.0184, 1.45e-6)):
        text += (
            f"[[section]]\nlength_m = 0.1528\nei_n_m2 = {ei}\nlinear_density_kg_m = 0.5\n"
            "max_pressure_kpa = 200.0\nplate_length_m = 0.011\nplate_mass_kg = 0.010\n"
        )
        for a in (0.0, 120.0, 240.0):
            text += f"[[section.chamber]]\nangle_deg = {a}\ncoefficient_m3 = {s}\n"
    return ancf.Robot.from_toml_str(text)


def test_the_known_jump_is_reported():
    robot = horizontal()
    tip = robot.forward([0.0] * 6, payload_kg=0.03).tip_m
    a = 0.5 + 2 * math.pi * np.arange(41) / 120
    targets = np.stack(
        [np.full(41, tip[0] - 0.008), tip[1] + 0.015 * np.cos(a), tip[2] + 0.015 * np.sin(a)],
        axis=1,
    )
    r = robot.track(targets, payload_kg=0.03)
    assert [i for i, s in enumerate(r.status) if s != "ok"] == [35]
    assert r.status[35] == "branch-jump" and r.branch_jumps == 1
    assert r.reachable.all() and r.unreachable == 0
    assert "would jump here" in r.reasons[35] and r.reasons[34] is None
    d = r.to_dict()
    assert d["summary"]["branch_jumps"] == 1 and d["points"][35]["status"] == "branch-jump"
    # Row i is line i + 2 of the same targets as a CSV with a header (the CLI reports line 37).
    assert d["summary"]["first_branch_jump_lines"] == [37]
    # Independent: fresh forward solves at the neighbouring answers' pressures.
    f34 = robot.forward(r.pressures_kpa[34], payload_kg=0.03)
    f35 = robot.forward(r.pressures_kpa[35], payload_kg=0.03)
    assert np.linalg.norm(f34.tip_m - targets[34]) < 1e-8
    assert np.linalg.norm(f35.tip_m - targets[35]) < 1e-8
    gap = np.max(np.linalg.norm(f34.backbone_m - f35.backbone_m, axis=1))
    assert gap > 20 * np.linalg.norm(targets[35] - targets[34])


def test_the_shipped_circle_has_no_jump():
    robot = ancf.Robot.from_toml(REPO / "examples" / "robots" / "spatial-three-chamber.toml")
    lines = (REPO / "examples" / "trajectories" / "spatial-circle.csv").read_text().splitlines()
    rows = [[float(x) for x in l.split(",")] for l in lines if l and l[0] not in "#t"]
    r = robot.track(np.array(rows)[:, 1:4])
    assert len(r) == 37
    assert r.branch_jumps == 0 and set(r.status) == {"ok"}
