"""Issue 11, parts 1–3 from Python: end plates (``plates_m``), nonlinear chambers and
pressure-dependent EI through robot dicts, and ``identify_chambers(degree=...)``."""

import numpy as np
import pytest

import ancf
from conftest import REPO


def test_plates_m_one_entry_per_section_ending_at_the_tip():
    robot = ancf.Robot.from_toml(str(REPO / "examples/robots/paper-with-plates.toml"))
    f = robot.forward(pressures_kpa=[100, -60], payload_kg=0.03)
    plates = f.plates_m
    assert plates.shape == (2, 2, 2) and plates.dtype == np.float64
    # Each plate starts at its section's last node and is as long as the file says.
    assert plates[0, 0].tolist() == f.nodes[4, :2].tolist()
    assert plates[1, 0].tolist() == f.nodes[-1, :2].tolist()
    assert np.linalg.norm(plates[0, 1] - plates[0, 0]) == pytest.approx(0.0222, rel=1e-12)
    assert np.linalg.norm(plates[1, 1] - plates[1, 0]) == pytest.approx(0.0111, rel=1e-12)
    # The tip is the tip plate's far end; to_dict carries the same plates.
    assert f.tip_m.tolist() == pytest.approx(plates[1, 1].tolist(), abs=1e-15)
    assert np.array(f.to_dict()["plates_m"]).tolist() == plates.tolist()
    # Without plates, each entry is one point: the section's last node.
    bare = ancf.Robot.paper().forward(pressures_kpa=[100, -60])
    assert (bare.plates_m[:, 0] == bare.plates_m[:, 1]).all()


def test_curve_and_ei_of_p_keys_round_trip_and_change_the_answer():
    d = ancf.Robot.paper().to_dict()
    assert "plate_length_m" not in d["section"][0]
    s = d["section"][0]
    s["chamber_quadratic_m3_per_kpa"] = [-1.2e-9, 1e-9]
    s["chamber_cubic_m3_per_kpa2"] = [-1e-12, 0.0]
    s["ei_per_kpa_n_m2"] = 3e-5
    robot = ancf.Robot.from_dict(d)
    assert robot.to_dict() == d
    assert ancf.Robot.from_toml_str(robot.to_toml()).to_dict() == d
    f = robot.forward(pressures_kpa=[150, 0])
    p = 150.0
    m = 1000 * p * (1.23e-6 - 1.2e-9 * p - 1e-12 * p * p)
    assert f.torques_n_m[0] == pytest.approx(m, rel=1e-12)
    # The inverse gives the pressures back through the curve.
    inv = robot.inverse(f.tip_m)
    assert robot.forward(pressures_kpa=inv.pressures_kpa).tip_m == pytest.approx(
        f.tip_m.tolist(), abs=1e-9
    )


def test_bad_curves_and_plates_are_value_errors_naming_the_key():
    d = ancf.Robot.paper().to_dict()
    d["section"][1]["plate_mass_kg"] = -0.01
    with pytest.raises(ValueError, match="plate_mass_kg"):
        ancf.Robot.from_dict(d)
    d = ancf.Robot.paper().to_dict()
    d["section"][0]["chamber_quadratic_m3_per_kpa"] = [-1e-8, 0.0]
    with pytest.raises(ValueError, match="chamber_quadratic_m3_per_kpa"):
        ancf.Robot.from_dict(d)
    d = ancf.Robot.paper().to_dict()
    d["section"][0]["ei_per_kpa_n_m2"] = -1e-3
    with pytest.raises(ValueError, match="ei_per_kpa_n_m2"):
        ancf.Robot.from_dict(d)


def test_identify_chambers_degree_3_recovers_a_cubic():
    ei, length = 0.0231, 0.1528
    curves = {1: (1.23e-6, -1.5e-9, -1e-12), 2: (-1.36e-6, -2e-9, 1e-11)}
    c, p, a = [], [], []
    for ch, (s, q, cu) in curves.items():
        for kpa in [20.0, 60.0, 100.0, 140.0, 180.0]:
            c.append(ch)
            p.append(kpa)
            a.append(np.degrees(1000 * kpa * (s + q * kpa + cu * kpa**2) * length / ei))
    r = ancf.identify_chambers(ei, length, c, p, a, degree=3).to_dict()
    assert r["degree"] == 3
    assert r["chamber_quadratic_m3_per_kpa"] == pytest.approx([-1.5e-9, -2e-9], rel=1e-6)
    assert r["chamber_cubic_m3_per_kpa2"] == pytest.approx([-1e-12, 1e-11], rel=1e-5)
    assert "chamber_quadratic_m3_per_kpa" not in ancf.identify_chambers(
        ei, length, c, p, a
    ).to_dict()
    with pytest.raises(ValueError, match="degree"):
        ancf.identify_chambers(ei, length, c, p, a, degree=4)
