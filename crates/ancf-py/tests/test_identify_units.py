"""Unit heuristics of identify_chambers / identify_flexural and how to overrule them
(``units_checked=True``, the CLI's ``--units-checked``); absurd inputs are ValueErrors
naming the input, never results with non-finite numbers; ChambersResult carries the
nonlinear chamber terms under the robot-file keys. Fits are checked against the closed form
S = EI θ / (L P) and against forward solves of the same model."""

import math

import numpy as np
import pytest

import ancf

EI, L = 0.0231, 0.1528


def arc_deg(s_m3, p_kpa):
    """The arc method's bending angle of a chamber coefficient, degrees."""
    return math.degrees(s_m3 * p_kpa * 1e3 * L / EI)


def small_bends(s1=5.2e-7):
    """Real small-bend tests: 1° at 5 kPa to 3° at 15 kPa, both chambers."""
    c, p, a = [], [], []
    for kpa in (5.0, 10.0, 15.0):
        for chamber, sign in ((1, 1.0), (2, -1.0)):
            c.append(chamber)
            p.append(kpa)
            a.append(sign * arc_deg(s1, kpa))
    assert 0.9 < min(abs(x) for x in a) and max(abs(x) for x in a) < 3.2
    return c, p, a


def test_small_bends_are_refused_as_radians_unless_units_checked():
    c, p, a = small_bends()
    with pytest.raises(ValueError, match=r"looks like radians.*units_checked=True"):
        ancf.identify_chambers(EI, L, c, p, a)
    for how, tol in (("arc", 1e-12), ("model", 3e-4)):
        fit = ancf.identify_chambers(EI, L, c, p, a, units_checked=True, torque_from=how)
        s = fit.chamber_coefficients_m3
        assert abs(s[0] / 5.2e-7 - 1) < tol and abs(s[1] / -5.2e-7 - 1) < tol, (how, s)
        assert all(math.isfinite(v) for v in np.ravel(fit.ci95_m3))


def test_units_checked_never_returns_a_fit_that_bends_nothing():
    with pytest.raises(ValueError, match="chamber 1: .*nothing that bends a section"):
        ancf.identify_chambers(EI, L, [1, 1, 2, 2], [50, 100, 50, 100],
                               [1e-300, 2e-300, -1e-300, -2e-300], units_checked=True)


def test_megapascal_pressures_are_refused_naming_the_unit():
    c, p, a = [], [], []
    for mpa in (0.05, 0.1, 0.15):
        c += [1, 2]
        p += [mpa, mpa]
        a += [arc_deg(1.23e-6, mpa * 1e3), arc_deg(-1.36e-6, mpa * 1e3)]
    with pytest.raises(ValueError, match=r"pressure_kpa .*megapascals.*units_checked=True"):
        ancf.identify_chambers(EI, L, c, p, a)
    # Overruled, the fit is what the numbers say: 1000 × the real S.
    fit = ancf.identify_chambers(EI, L, c, p, a, units_checked=True)
    assert abs(fit.chamber_coefficients_m3[0] / 1.23e-3 - 1) < 1e-9
    # In kPa, no flag is needed.
    kpa = [x * 1e3 for x in p]
    fit = ancf.identify_chambers(EI, L, c, kpa, a)
    assert abs(fit.chamber_coefficients_m3[0] / 1.23e-6 - 1) < 1e-9


@pytest.mark.parametrize("bad", [200.0, -181.0, 1e308])
@pytest.mark.parametrize("how", ["arc", "model"])
def test_angles_beyond_a_half_turn_are_refused_by_both_methods(bad, how):
    c, p, a = [1, 1, 2, 2], [50, 100, 50, 100], [10.0, bad, -10.0, -20.0]
    with pytest.raises(ValueError, match=r"row 2: angle_deg = .* is outside -180 to 180"):
        ancf.identify_chambers(EI, L, c, p, a, torque_from=how, units_checked=True)


def test_flexural_grams_and_millimetres():
    with pytest.raises(ValueError, match=r"tip_mass_kg = 50 looks like grams.*units_checked=True"):
        ancf.identify_flexural(L, 0.5, 50.0, -0.04)
    # Overruled: a 50 kg mass, fitted as given; the model deflection reproduces the reading.
    fit = ancf.identify_flexural(L, 0.5, 50.0, -0.04, units_checked=True)
    assert math.isfinite(fit.ei_n_m2) and abs(fit.model_deflection_m[0] + 0.04) < 1e-9
    with pytest.raises(ValueError, match=r"looks like millimetres.*units_checked=True"):
        ancf.identify_flexural(L, 0.5, 0.05, -40.0)
    # Overruled, a deflection beyond the length is still impossible.
    with pytest.raises(ValueError, match="is impossible for any positive EI"):
        ancf.identify_flexural(L, 0.5, 0.05, -40.0, units_checked=True)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(elements=1000), r"elements = 1000 is outside 1 to 64: the solver has room for 65 nodes"),
        (dict(ea_n=1e308), r"ea_n = 1e308 is outside"),
        (dict(ea_n=1e-300), r"ea_n = 1e-300 is outside"),
        (dict(gravity_m_s2=1e308), r"gravity_m_s2 = 1e308 is outside 0 to 100"),
        (dict(gravity_m_s2=1e-300), r"the fitted EI = .* is outside 1e-9 to 1e9"),
    ],
)
def test_flexural_parameters_are_range_checked(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ancf.identify_flexural(L, 0.5, 0.05, -0.04, **kwargs)


def test_chambers_snippet_arguments_are_range_checked():
    c, p, a = small_bends()
    fit = ancf.identify_chambers(EI, L, c, p, a, units_checked=True)
    for kwargs, match in (
        (dict(max_pressure_kpa=1e308), "max_pressure_kpa = 1e308 is outside"),
        (dict(max_pressure_kpa=1e-300), "max_pressure_kpa = 1e-300 is outside"),
        (dict(linear_density_kg_m=1e308), "linear_density_kg_m = 1e308 is outside"),
        (dict(elements=1000), "elements = 1000 is outside 1 to 64"),
    ):
        with pytest.raises(ValueError, match=match):
            fit.toml_section(**kwargs)
    # What is printed loads as a robot file.
    ancf.Robot.from_toml_str(fit.toml_section(elements=64, max_pressure_kpa=20.0))


def test_chambers_result_has_the_curve_terms_under_the_robot_file_keys():
    # Arc angles of cubic chamber curves M = 1000·p·(S + Q·p + C·p²): the closed form.
    curves = {1: (1.23e-6, -1.5e-9, -1e-12), 2: (-1.36e-6, -2e-9, 1e-11)}
    c, p, a = [], [], []
    for ch, (s, q, cu) in curves.items():
        for kpa in (20.0, 60.0, 100.0, 140.0, 180.0):
            c.append(ch)
            p.append(kpa)
            a.append(math.degrees(1000 * kpa * (s + q * kpa + cu * kpa**2) * L / EI))
    fit = ancf.identify_chambers(EI, L, c, p, a, degree=3)
    assert fit.degree == 3
    got_q, got_c = fit.chamber_quadratic_m3_per_kpa, fit.chamber_cubic_m3_per_kpa2
    assert got_q.shape == (2,) and got_c.shape == (2,)
    assert list(got_q) == pytest.approx([-1.5e-9, -2e-9], rel=1e-6)
    assert list(got_c) == pytest.approx([-1e-12, 1e-11], rel=1e-5)
    d = fit.to_dict()
    assert list(d["chamber_quadratic_m3_per_kpa"]) == list(got_q)
    assert list(d["chamber_cubic_m3_per_kpa2"]) == list(got_c)
    # At degree 2 the cubic terms are 0; at degree 1 both, as a robot file without the keys.
    two = ancf.identify_chambers(EI, L, c, p, a, degree=2)
    assert two.degree == 2 and list(two.chamber_cubic_m3_per_kpa2) == [0.0, 0.0]
    lin = ancf.identify_chambers(EI, L, c, p, a)
    assert lin.degree == 1 and list(lin.chamber_quadratic_m3_per_kpa) == [0.0, 0.0]
    assert list(lin.chamber_cubic_m3_per_kpa2) == [0.0, 0.0]


def test_robot_description_errors_name_the_key_in_plain_words():
    d = ancf.Robot.paper().to_dict()
    d["section"][1]["length_m"] = "long"
    with pytest.raises(ValueError, match=r"section\[1\]\.length_m: invalid type.*expected a number") as e:
        ancf.Robot.from_dict(d)
    assert "f64" not in str(e.value)
    d = ancf.Robot.paper().to_dict()
    d["section"][0]["elements"] = 1000
    with pytest.raises(ValueError, match=r"section 1: elements = 1000: .*room for 65"):
        ancf.Robot.from_dict(d)
