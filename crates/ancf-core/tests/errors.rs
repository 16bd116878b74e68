//! Bad input gives the typed error, never a panic: robot descriptions, solver capacity, loads,
//! pressures and torques, warm starts; then a fuzz loop over random bit patterns.
//!
//! Run with `cargo test --release --test errors`.

mod common;

use std::panic::{catch_unwind, AssertUnwindSafe};

use ancf_core::{
    ActuationError, Base, Config, Load, Robot, RobotError, Section, SolveError, Solver,
    MAX_SECTIONS,
};
use nalgebra::Vector4;

use common::Rng;

/// A value that breaks things: random bits (often huge, tiny, NaN) or a special one.
fn weird(rng: &mut Rng) -> f64 {
    const SPECIAL: [f64; 14] = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        f64::MIN,
        1e300,
        -1e300,
        1e-300,
        1.0,
        -1.0,
    ];
    if rng.below(2) == 0 {
        f64::from_bits(rng.next_u64())
    } else {
        SPECIAL[rng.below(SPECIAL.len())]
    }
}

/// Mostly a plausible value in `[lo, hi]`, sometimes a weird one.
fn value(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    if rng.below(8) == 0 {
        weird(rng)
    } else {
        lo + (hi - lo) * rng.unit()
    }
}

fn good() -> Section<f64> {
    Robot::<f64>::paper().sections()[1]
}

fn base() -> Base<f64> {
    Base {
        angle_rad: -std::f64::consts::FRAC_PI_2,
        offset_m: 0.0,
    }
}

/// Builds a two-section robot whose second section is `bad` and checks the error names
/// section 2 and `field`.
fn expect_invalid(bad: Section<f64>, field: &str, what: &str) {
    let err = Robot::new(&[good(), bad], base(), 9.81).expect_err(what);
    match err {
        RobotError::Invalid {
            section: Some(1),
            field: f,
            reason,
        } => {
            assert_eq!(f, field, "{what}: wrong field");
            assert!(!reason.is_empty());
            let shown = err.to_string();
            assert!(
                shown.starts_with(&format!("section 2: {field} ")),
                "{what}: Display is {shown:?}"
            );
        }
        other => panic!("{what}: expected Invalid in section 2, got {other:?}"),
    }
    // The same section first is reported as section 1.
    let err = Robot::new(&[bad, good()], base(), 9.81).expect_err(what);
    assert!(
        matches!(err, RobotError::Invalid { section: Some(0), field: f, .. } if f == field),
        "{what} as section 1: {err:?}"
    );
    assert!(err.to_string().starts_with(&format!("section 1: {field} ")));
}

const NON_POSITIVE: [f64; 6] = [0.0, -0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

#[test]
fn invalid_section_fields() {
    assert!(Robot::new(&[good(), good()], base(), 9.81).is_ok());
    for v in NON_POSITIVE {
        let mut s = good();
        s.length_m = v;
        expect_invalid(s, "length_m", &format!("length {v}"));
        let mut s = good();
        s.ei_n_m2 = v;
        expect_invalid(s, "ei_n_m2", &format!("EI {v}"));
        expect_invalid(good().with_ea_n(v), "ea_n", &format!("EA {v}"));
        let mut s = good();
        s.max_pressure_pa = v;
        // Named as in the robot file, which gives the limit in kPa.
        expect_invalid(s, "max_pressure_kpa", &format!("max pressure {v}"));
    }
    expect_invalid(good().with_elements(0), "elements", "0 elements");
    for v in [-1e-9, -0.5, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut s = good();
        s.linear_density_kg_m = v;
        expect_invalid(s, "linear_density_kg_m", &format!("density {v}"));
    }
    // A weightless section is fine.
    let mut s = good();
    s.linear_density_kg_m = 0.0;
    assert!(Robot::new(&[good(), s], base(), 9.81).is_ok());
    for v in [0.0, -1e-6, f64::NAN, f64::INFINITY] {
        let mut s = good();
        s.chamber_coefficients_m3[0] = v;
        expect_invalid(s, "chamber_coefficients_m3", &format!("S1 {v}"));
    }
    for v in [0.0, 1e-6, f64::NAN, f64::NEG_INFINITY] {
        let mut s = good();
        s.chamber_coefficients_m3[1] = v;
        expect_invalid(s, "chamber_coefficients_m3", &format!("S2 {v}"));
    }
    for n in [0usize, 3, 4, usize::MAX] {
        let mut s = good();
        s.chambers = n;
        expect_invalid(s, "chamber_coefficients_m3", &format!("{n} chambers"));
    }
    // One chamber: the unused second coefficient is not checked.
    let mut s = good();
    s.chambers = 1;
    s.chamber_coefficients_m3[1] = 5.0;
    assert!(Robot::new(&[good(), s], base(), 9.81).is_ok());
}

#[test]
fn invalid_robot_wide_fields() {
    assert_eq!(
        Robot::<f64>::new(&[], base(), 9.81),
        Err(RobotError::NoSections)
    );
    assert!(!RobotError::NoSections.to_string().is_empty());
    let many = [good(); MAX_SECTIONS + 1];
    assert!(Robot::new(&many[..MAX_SECTIONS], base(), 9.81).is_ok());
    let err = Robot::new(&many, base(), 9.81).unwrap_err();
    assert_eq!(
        err,
        RobotError::TooManySections {
            count: MAX_SECTIONS + 1,
            max: MAX_SECTIONS
        }
    );
    assert!(err.to_string().contains(&MAX_SECTIONS.to_string()));
    let global = |b: Base<f64>, g: f64, field: &str| {
        let err = Robot::new(&[good()], b, g).unwrap_err();
        assert!(
            matches!(err, RobotError::Invalid { section: None, field: f, .. } if f == field),
            "base {b:?}, gravity {g}: {err:?}"
        );
        assert!(err.to_string().starts_with(field), "{err}");
    };
    for a in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        // Named as in the robot file, which gives the angle in degrees.
        global(
            Base {
                angle_rad: a,
                offset_m: 0.0,
            },
            9.81,
            "base.angle_deg",
        );
        let err = Robot::<f64>::paper().with_base_angle_rad(a).unwrap_err();
        assert!(matches!(
            err,
            RobotError::Invalid {
                section: None,
                field: "base.angle_deg",
                ..
            }
        ));
    }
    for o in [-1e-9, -1.0, f64::NAN, f64::INFINITY] {
        global(
            Base {
                angle_rad: 0.0,
                offset_m: o,
            },
            9.81,
            "base.offset_m",
        );
    }
    for g in [f64::NAN, -9.81, f64::INFINITY, f64::NEG_INFINITY] {
        global(base(), g, "gravity_m_s2");
    }
    assert!(Robot::new(&[good()], base(), 0.0).is_ok());
    let err = Robot::<f64>::paper()
        .with_elements_per_section(0)
        .unwrap_err();
    assert!(matches!(
        err,
        RobotError::Invalid {
            section: Some(0),
            field: "elements",
            ..
        }
    ));
}

/// Element counts so large that `1 + Σ elements` overflows `usize` must be refused (by the
/// robot or by the solver), not wrap around.
#[test]
fn huge_element_counts_are_errors_not_panics() {
    let huge = [
        vec![usize::MAX],
        vec![usize::MAX / 2 + 1, usize::MAX / 2 + 1],
        vec![usize::MAX / 2, usize::MAX / 2, 2],
        vec![1 << 40],
    ];
    let mut failures = Vec::new();
    for counts in huge {
        let secs: Vec<Section<f64>> = counts.iter().map(|&e| good().with_elements(e)).collect();
        let outcome = catch_unwind(|| match Robot::new(&secs, base(), 9.81) {
            Err(e) => format!("robot error {e:?}"),
            Ok(robot) => match Solver::<f64, 9>::new(&robot) {
                Err(SolveError::TooManyNodes { .. }) => "too many nodes".to_string(),
                Err(e) => format!("other solver error {e:?}"),
                Ok(_) => "accepted".to_string(),
            },
        });
        match outcome {
            Err(_) => failures.push(format!("{counts:?}: panicked")),
            Ok(s) if !(s.starts_with("robot error") || s == "too many nodes") => {
                failures.push(format!("{counts:?}: {s}"))
            }
            Ok(_) => {}
        }
    }
    assert!(failures.is_empty(), "element counts: {failures:?}");
}

#[test]
fn solver_capacity() {
    let robot = Robot::<f64>::paper(); // 9 nodes
    assert_eq!(
        Solver::<f64, 8>::new(&robot).unwrap_err(),
        SolveError::TooManyNodes {
            nodes: 9,
            capacity: 8
        }
    );
    assert!(Solver::<f64, 9>::new(&robot).is_ok());
    let err = Solver::<f64, 2>::new(&robot).unwrap_err();
    assert!(err.to_string().contains('9') && err.to_string().contains('2'));
}

#[test]
fn invalid_loads() {
    let robot = Robot::<f64>::paper();
    let solver = Solver::<f64, 17>::new(&robot).unwrap();
    let ok = Load::from_torques(&[0.1, -0.1]).unwrap();
    let sol = solver.solve(&ok).unwrap();
    let check = |load: Load<f64>, want: SolveError| {
        assert_eq!(solver.solve(&load).unwrap_err(), want, "solve {load:?}");
        assert_eq!(
            solver.solve_from(&sol, &load).unwrap_err(),
            want,
            "solve_from {load:?}"
        );
        assert_eq!(
            solver.solve_newton_from(&sol.config, &load).unwrap_err(),
            want,
            "solve_newton_from {load:?}"
        );
        assert!(!want.to_string().is_empty());
    };
    for torques in [&[][..], &[0.1][..], &[0.1, 0.1, 0.1][..]] {
        check(
            Load::from_torques(torques).unwrap(),
            SolveError::WrongTorqueCount {
                given: torques.len(),
                sections: 2,
            },
        );
    }
    assert_eq!(
        Load::<f64>::from_torques(&[0.0; MAX_SECTIONS + 1]).unwrap_err(),
        SolveError::WrongTorqueCount {
            given: MAX_SECTIONS + 1,
            sections: MAX_SECTIONS
        }
    );
    let invalid = |field| SolveError::InvalidLoad {
        field,
        reason: match field {
            "payload_kg" => "must be finite and not negative",
            _ => "must be finite",
        },
    };
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        check(
            Load::from_torques(&[0.1, bad]).unwrap(),
            invalid("torques_n_m"),
        );
        check(
            Load::from_torques(&[bad, 0.0]).unwrap(),
            invalid("torques_n_m"),
        );
        check(ok.with_payload_kg(bad), invalid("payload_kg"));
        check(ok.with_tip_force_n(bad, 0.0), invalid("tip_force_n"));
        check(ok.with_tip_force_n(0.0, bad), invalid("tip_force_n"));
    }
    check(ok.with_payload_kg(-1e-6), invalid("payload_kg"));
    let shown = invalid("payload_kg").to_string();
    assert!(shown.contains("payload_kg"), "{shown}");
    // A start solution carrying an invalid load is refused too.
    let mut broken = sol;
    broken.load = ok.with_payload_kg(f64::NAN);
    assert_eq!(
        solver.solve_from(&broken, &ok).unwrap_err(),
        invalid("payload_kg")
    );
}

#[test]
fn warm_start_from_another_robot() {
    let robot = Robot::<f64>::paper(); // 9 nodes
    let other = robot.with_elements_per_section(5).unwrap(); // 11 nodes
    let s9 = Solver::<f64, 17>::new(&robot).unwrap();
    let s11 = Solver::<f64, 17>::new(&other).unwrap();
    let load = Load::from_torques(&[0.1, -0.1]).unwrap();
    let sol = s9.solve(&load).unwrap();
    let want = SolveError::StartMismatch {
        given: 9,
        nodes: 11,
    };
    assert_eq!(s11.solve_from(&sol, &load).unwrap_err(), want);
    assert_eq!(s11.solve_newton_from(&sol.config, &load).unwrap_err(), want);
    let back = s11.solve(&load).unwrap();
    assert_eq!(
        s9.solve_from(&back, &load).unwrap_err(),
        SolveError::StartMismatch {
            given: 11,
            nodes: 9
        }
    );
    assert!(want.to_string().contains("11"));
    // Config::from_nodes refuses what it cannot hold.
    let nodes = vec![Vector4::new(0.0, 0.0, 1.0, 0.0); 18];
    assert!(Config::<f64, 17>::from_nodes(&nodes).is_none());
    assert!(Config::<f64, 17>::from_nodes(&nodes[..1]).is_none());
    let mut nan = nodes[..9].to_vec();
    nan[4][2] = f64::NAN;
    assert!(Config::<f64, 17>::from_nodes(&nan).is_none());
    assert!(Config::<f64, 17>::from_nodes(&nodes[..9]).is_some());
}

#[test]
fn pressures_out_of_range() {
    let robot = Robot::<f64>::paper();
    for (p, section) in [
        ([250e3, 0.0], 0usize),
        ([0.0, 250e3], 1),
        ([-250e3, 0.0], 0),
        ([0.0, -250e3], 1),
        ([200e3 * (1.0 + 1e-9), 0.0], 0),
        ([0.0, -200.001e3], 1),
    ] {
        let err = robot.load_from_pressures_pa(&p).unwrap_err();
        match err {
            ActuationError::AboveLimit {
                section: s,
                pressure_pa,
                limit_pa,
            } => {
                assert_eq!(s, section, "{p:?}");
                assert_eq!(pressure_pa, p[section], "{p:?}");
                assert_eq!(limit_pa, 200e3);
            }
            other => panic!("{p:?}: {other:?}"),
        }
        let shown = err.to_string();
        assert!(
            shown.contains(&format!("section {}", section + 1)) && shown.contains("200.0 kPa"),
            "{p:?}: {shown}"
        );
        if p[section].abs() == 250e3 {
            assert!(shown.contains("250.0 kPa"), "{shown}");
        }
    }
    // The limit itself is allowed.
    for p in [[200e3, -200e3], [-200e3, 200e3], [0.0, -0.0]] {
        assert!(robot.load_from_pressures_pa(&p).is_ok(), "{p:?}");
    }
    for (p, section) in [
        ([f64::NAN, 0.0], 0usize),
        ([0.0, f64::INFINITY], 1),
        ([0.0, f64::NEG_INFINITY], 1),
    ] {
        let err = robot.load_from_pressures_pa(&p).unwrap_err();
        assert_eq!(err, ActuationError::NotFinite { section }, "{p:?}");
        assert!(err
            .to_string()
            .contains(&format!("section {}", section + 1)));
    }
    for p in [&[][..], &[0.0][..], &[0.0, 0.0, 0.0][..]] {
        let err = robot.load_from_pressures_pa(p).unwrap_err();
        assert_eq!(
            err,
            ActuationError::WrongCount {
                given: p.len(),
                sections: 2
            }
        );
        assert!(err.to_string().contains(&p.len().to_string()));
    }
    let mut out = [0.0; 2];
    assert_eq!(
        robot.pressures_from_torques_pa(&[0.1], &mut out),
        Err(ActuationError::WrongCount {
            given: 1,
            sections: 2
        })
    );
    assert!(matches!(
        robot.pressures_from_torques_pa(&[0.1, 0.1], &mut out[..1]),
        Err(ActuationError::WrongCount { .. })
    ));
    assert!(matches!(
        robot.pressures_from_torques_pa(&[0.1, 1.0], &mut out),
        Err(ActuationError::AboveLimit { section: 1, .. })
    ));
}

/// `M = S₁ P̄` for `P̄ ≥ 0` and `M = −S₂ P̄` for `P̄ < 0` (model page, *Signed pressures*), and the inverse.
#[test]
fn torque_pressure_round_trip() {
    let robot = Robot::<f64>::paper();
    for (i, s) in robot.sections().iter().enumerate() {
        let [s1, s2] = s.chamber_coefficients_m3;
        for k in -20..=20 {
            let p = 10e3 * k as f64; // −200 .. 200 kPa, both chambers
            let m = s.torque_from_signed_pressure_pa(i, p).unwrap();
            let closed = if p >= 0.0 { s1 * p } else { -s2 * p };
            assert!(
                (m - closed).abs() <= 1e-15 * closed.abs(),
                "{p}: {m} vs {closed}"
            );
            if p != 0.0 {
                assert_eq!(m.signum(), p.signum(), "{p} Pa gives {m} N·m");
            }
            let back = s.signed_pressure_from_torque_pa(i, m).unwrap();
            assert!(
                (back - p).abs() <= 1e-9,
                "section {i}: {p} Pa → {m} N·m → {back} Pa"
            );
        }
        // Torques to pressures and back, both signs, up to the limit exactly.
        let (m_max, m_min) = (s1 * s.max_pressure_pa, s2 * s.max_pressure_pa);
        for f in [0.0, 1e-9, 0.3, 0.999, 1.0] {
            for m in [m_max * f, m_min * f] {
                let p = s.signed_pressure_from_torque_pa(i, m).unwrap();
                assert!(p.abs() <= s.max_pressure_pa * (1.0 + 1e-12));
                assert!(m == 0.0 || p.signum() == m.signum(), "{m} → {p}");
                let back = s.torque_from_signed_pressure_pa(i, p).unwrap_or_else(|e| {
                    panic!("section {i}: torque {m} N·m → {p} Pa, which is refused: {e}")
                });
                assert!((back - m).abs() <= 1e-12 * m_max, "{m} → {p} → {back}");
            }
        }
        // Beyond the limit: an error naming the section and the limit.
        for m in [m_max * 1.01, m_min * 1.01, 1e3, -1e3] {
            let err = s.signed_pressure_from_torque_pa(i, m).unwrap_err();
            match err {
                ActuationError::AboveLimit {
                    section, limit_pa, ..
                } => {
                    assert_eq!((section, limit_pa), (i, 200e3));
                }
                other => panic!("{m}: {other:?}"),
            }
            let shown = err.to_string();
            assert!(shown.contains(&format!("section {}", i + 1)) && shown.contains("200.0 kPa"));
        }
        for m in [f64::NAN, f64::INFINITY] {
            assert_eq!(
                s.signed_pressure_from_torque_pa(i, m),
                Err(ActuationError::NotFinite { section: i })
            );
        }
    }
    // A section with chamber 1 only cannot bend clockwise.
    let mut one = good();
    one.chambers = 1;
    let robot = Robot::new(&[good(), one], base(), 9.81).unwrap();
    let s = robot.sections()[1];
    assert_eq!(
        s.torque_from_signed_pressure_pa(1, -1e3),
        Err(ActuationError::NoChamber { section: 1 })
    );
    assert_eq!(
        s.signed_pressure_from_torque_pa(1, -1e-3),
        Err(ActuationError::NoChamber { section: 1 })
    );
    assert!(s.torque_from_signed_pressure_pa(1, 1e3).is_ok());
    let err = robot.load_from_pressures_pa(&[0.0, -1e3]).unwrap_err();
    assert_eq!(err, ActuationError::NoChamber { section: 1 });
    assert!(err.to_string().contains("section 2"));
}

// ---------------------------------------------------------------------------------------------
// Fuzz
// ---------------------------------------------------------------------------------------------

fn random_section(rng: &mut Rng, elements: usize) -> Section<f64> {
    let mut s = Section::new(
        value(rng, 0.02, 0.5),
        elements,
        value(rng, 1e-3, 0.1),
        value(rng, 0.0, 2.0),
        [value(rng, 1e-7, 3e-6), -value(rng, 1e-7, 3e-6)],
        value(rng, 5e4, 5e5),
    );
    if rng.below(4) == 0 {
        s = s.with_ea_n(value(rng, 1.0, 1e6));
    }
    s.chambers = match rng.below(20) {
        0 => 0,
        1 => 3,
        2..=5 => 1,
        _ => 2,
    };
    s
}

/// One random robot and load, exercising every entry point; returns what happened (for the
/// statistics) or panics.
fn fuzz_case(rng: &mut Rng) -> &'static str {
    const CAP: usize = 6;
    let sections = 1 + rng.below(3) - usize::from(rng.below(40) == 0);
    let mut secs = Vec::new();
    for _ in 0..sections {
        let e = match rng.below(40) {
            0 => 0,
            1 => 7, // more nodes than the capacity
            _ => 1 + rng.below(4 / sections.max(1)),
        };
        secs.push(random_section(rng, e));
    }
    let b = Base {
        angle_rad: value(rng, -4.0, 4.0),
        offset_m: value(rng, 0.0, 0.05),
    };
    let robot = match Robot::new(&secs, b, value(rng, 0.0, 20.0)) {
        Ok(r) => r,
        Err(e) => {
            let _ = e.to_string();
            return "robot error";
        }
    };
    let solver = match Solver::<f64, CAP>::new(&robot) {
        Ok(s) => s,
        Err(e) => {
            let _ = e.to_string();
            return "capacity error";
        }
    };
    let n = robot.sections().len();
    let count = if rng.below(30) == 0 { n + 1 } else { n };
    let pressures: Vec<f64> = (0..count).map(|_| value(rng, -3e5, 3e5)).collect();
    let torques: Vec<f64> = (0..count).map(|_| value(rng, -0.4, 0.4)).collect();
    if let Err(e) = robot.load_from_pressures_pa(&pressures) {
        let _ = e.to_string();
    }
    let mut out = vec![0.0; count];
    let _ = robot.pressures_from_torques_pa(&torques, &mut out);
    for (i, s) in robot.sections().iter().enumerate() {
        let _ = s.signed_pressure_from_torque_pa(i, torques[i.min(count - 1)]);
        let _ = s.torque_from_signed_pressure_pa(i, pressures[i.min(count - 1)]);
    }
    let load = match Load::from_torques(&torques) {
        Ok(l) => l
            .with_payload_kg(value(rng, 0.0, 0.1))
            .with_tip_force_n(value(rng, -0.5, 0.5), value(rng, -0.5, 0.5)),
        Err(_) => return "load error",
    };
    let _ = solver.arcs(load.torques_n_m());
    let _ = solver.straight();
    let nodes = solver.node_count();
    let mut g = vec![Vector4::zeros(); nodes];
    let sol = match solver.solve(&load) {
        Ok(sol) => sol,
        Err(e) => {
            let _ = e.to_string();
            return "solve error";
        }
    };
    let _ = sol.tip();
    let next = Load::from_torques(&torques[..n.min(count)])
        .map(|l| l.with_payload_kg(value(rng, 0.0, 0.1)));
    if let Ok(next) = next {
        let _ = solver.solve_from(&sol, &next).map_err(|e| e.to_string());
        let _ = solver.solve_newton_from(&sol.config, &next);
        let _ = solver.energy(&sol.config, &next);
        solver.gradient(&sol.config, &next, &mut g).unwrap();
        let k = solver.tangent(&sol.config, &next);
        let mut f = ancf_core::tridiag::Factor::new(k.len);
        if k.factor_into(&mut f) {
            f.solve_in_place(&mut g[1..]);
        }
    }
    // A random start configuration, odd values included.
    let start: Vec<Vector4<f64>> = (0..nodes)
        .map(|_| {
            Vector4::new(
                value(rng, -0.5, 0.5),
                value(rng, -0.5, 0.5),
                value(rng, -1.5, 1.5),
                value(rng, -1.5, 1.5),
            )
        })
        .collect();
    if let Some(c) = Config::<f64, CAP>::from_nodes(&start) {
        let _ = solver.energy(&c, &load);
        solver.gradient(&c, &load, &mut g).unwrap();
        let _ = solver.tangent(&c, &load);
        let _ = solver.solve_newton_from(&c, &load);
        let _ = c.tip_angle_rad();
    }
    "solved"
}

#[test]
fn fuzz_never_panics() {
    let mut rng = Rng::from_state(0x2545_F491_4F6C_DD1D);
    let mut panics = Vec::new();
    let mut outcomes = std::collections::BTreeMap::new();
    let start = std::time::Instant::now();
    for case in 0..2000 {
        let seed = rng.next_u64();
        let result = catch_unwind(AssertUnwindSafe(|| {
            fuzz_case(&mut Rng::from_state(seed | 1))
        }));
        match result {
            Ok(what) => *outcomes.entry(what).or_insert(0) += 1,
            Err(_) => panics.push((case, seed | 1)),
        }
    }
    // The loop must cover every stage, not stop at the first validation.
    assert!(
        outcomes.get("solved").copied().unwrap_or(0) > 200
            && outcomes.get("robot error").copied().unwrap_or(0) > 100,
        "coverage: {outcomes:?}"
    );
    assert!(
        panics.is_empty(),
        "{} of 2000 fuzz cases panicked (case, seed; replay with fuzz_case(&mut Rng::from_state(seed))): \
         {:?}; outcomes {outcomes:?}",
        panics.len(),
        &panics[..panics.len().min(20)]
    );
    eprintln!("fuzz outcomes {outcomes:?} in {:?}", start.elapsed());
    assert!(start.elapsed().as_secs_f64() < 10.0);
}

/// The same in single precision, fewer cases.
#[test]
fn fuzz_never_panics_f32() {
    let mut rng = Rng::from_state(0x9E37_79B9_7F4A_7C15);
    let mut panics = Vec::new();
    for case in 0..300 {
        let seed = rng.next_u64() | 1;
        let r = catch_unwind(AssertUnwindSafe(|| {
            let mut rng = Rng::from_state(seed);
            let mut v = |lo: f64, hi: f64| value(&mut rng, lo, hi) as f32;
            let s = Section::<f32>::new(
                v(0.02, 0.5),
                2,
                v(1e-3, 0.1),
                v(0.0, 2.0),
                [v(1e-7, 3e-6), -v(1e-7, 3e-6)],
                v(5e4, 5e5),
            );
            let b = Base {
                angle_rad: v(-4.0, 4.0),
                offset_m: v(0.0, 0.05),
            };
            let g = v(0.0, 20.0);
            let Ok(robot) = Robot::new(&[s, s], b, g) else {
                return;
            };
            let solver = Solver::<f32, 5>::new(&robot).unwrap();
            let (p1, p2) = (v(-3e5, 3e5), v(-3e5, 3e5));
            if let Ok(load) = robot.load_from_pressures_pa(&[p1, p2]) {
                let load = load.with_payload_kg(v(0.0, 0.1));
                if let Ok(sol) = solver.solve(&load) {
                    let _ = solver.solve_from(&sol, &load.with_payload_kg(v(0.0, 0.1)));
                }
            }
        }));
        if r.is_err() {
            panics.push((case, seed));
        }
    }
    assert!(panics.is_empty(), "f32 fuzz cases panicked: {panics:?}");
}
