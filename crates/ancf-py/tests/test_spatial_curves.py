"""Spatial chamber torque curves and EI(P) from Python: a robot file's
`quadratic_m3_per_kpa`, `cubic_m3_per_kpa2` and `ei_per_kpa_n_m2` reach the solver (the
weightless arc of curvature 1000·p·(S + Q·p + C·p²) / (EI + k·Σp)), and a curve that falls
below the limit is a ValueError naming the key."""

import math
import pathlib

import numpy as np
import pytest

import ancf

REPO = pathlib.Path(__file__).resolve().parents[3]
EXAMPLE = REPO / "examples" / "robots" / "spatial-three-chamber.toml"

S, Q, C, K = 1.23e-6, -2e-9, 1e-11, 3e-5


def curved(q=Q, c=C, k=K):
    text = EXAMPLE.read_text().replace("gravity_m_s2 = [0.0, 0.0, -9.81]", "gravity_m_s2 = [0.0, 0.0, 0.0]")
    # The first section's chamber at 120° gets the curve, the section EI(P).
    text = text.replace(
        "angle_deg = 120.0\ncoefficient_m3 = 1.23e-6",
        f"angle_deg = 120.0\ncoefficient_m3 = 1.23e-6\nquadratic_m3_per_kpa = {q!r}\ncubic_m3_per_kpa2 = {c!r}",
        1,
    )
    text = text.replace("ei_n_m2 = 0.0231", f"ei_n_m2 = 0.0231\nei_per_kpa_n_m2 = {k!r}", 1)
    assert text.count("quadratic_m3_per_kpa") == 1 and text.count("ei_per_kpa_n_m2") == 1
    return ancf.Robot.from_toml_str(text)


def test_curve_and_ei_of_p_give_the_arc_of_their_formula():
    p = 150.0
    r = curved().forward(pressures_kpa=[0, p, 0, 0, 0, 0])
    k = 1e3 * p * (S + Q * p + C * p * p) / (0.0231 + K * p)
    l = 0.1528
    phi = k * l
    u = (1 - math.cos(phi)) / k + l * math.sin(phi)
    w = math.sin(phi) / k + l * math.cos(phi)
    a = math.radians(120)
    np.testing.assert_allclose(r.tip_m, [-u * math.cos(a), u * math.sin(a), -w], atol=2e-5)
    # and it is not the linear chamber's tip
    lin = curved(0.0, 0.0, 0.0).forward(pressures_kpa=[0, p, 0, 0, 0, 0])
    assert np.linalg.norm(lin.tip_m - r.tip_m) > 1e-3


def test_a_falling_curve_or_a_softening_past_zero_is_a_value_error():
    with pytest.raises(ValueError, match="chamber 2: quadratic_m3_per_kpa makes a torque that does not grow"):
        curved(q=-1e-8, c=0.0)
    with pytest.raises(ValueError, match="section 1: ei_per_kpa_n_m2 makes EI"):
        curved(k=-1e-4)
