//! The accuracy study: the ANCF solver on one weightless (or lightly loaded) section against
//! the references of this crate. Shared by `tests/statics_references.rs` (which asserts the
//! bound) and `examples/accuracy.rs` (which prints the table for the README).

use ancf_core::{Base, Load, Robot, Section, Solver};

use crate::{arc_tip, elastica_tip_load, tip_load_deflection, uniform_load_deflection};

/// Flexible length of the test section, m (the paper's section 1).
pub const LENGTH_M: f64 = 0.1528;
/// Flexural rigidity of the test section, N·m² (the paper's section 1).
pub const EI_N_M2: f64 = 0.0231;

/// One reference case and the solver's error on it.
#[derive(Clone, Debug)]
pub struct CaseError {
    /// What was solved.
    pub name: String,
    /// `|tip − reference| / L` for large-deflection cases; the relative deflection error
    /// for the small-deflection ones.
    pub error: f64,
}

fn section(elements: usize, rho: f64, ea_factor: Option<f64>) -> Section<f64> {
    let s = Section::new(LENGTH_M, elements, EI_N_M2, rho, [1.23e-6, -1.36e-6], 200e3);
    match ea_factor {
        Some(f) => {
            let l = LENGTH_M / elements as f64;
            s.with_ea_n(f * EI_N_M2 / (l * l))
        }
        None => s,
    }
}

fn tip(s: Section<f64>, gravity: f64, load: &Load<f64>) -> (f64, f64) {
    let base = Base {
        angle_rad: 0.0,
        offset_m: 0.0,
    };
    let robot = Robot::new(&[s], base, gravity).expect("valid robot");
    let sol = Solver::<f64, 65>::new(&robot)
        .expect("fits")
        .solve(load)
        .expect("converges");
    let t = sol.tip();
    (t.x_m, t.y_m)
}

/// Runs every case with `elements` elements; `ea_factor` replaces the default
/// `EA = DEFAULT_EA_FACTOR · EI / l²` when given.
pub fn run(elements: usize, ea_factor: Option<f64>) -> Vec<CaseError> {
    let (l, ei) = (LENGTH_M, EI_N_M2);
    let none = Load::from_torques(&[0.0]).expect("one torque");
    let mut out = Vec::new();
    for deg in [90.0f64, 180.0, 270.0] {
        let th = deg.to_radians();
        let load = Load::from_torques(&[ei * th / l]).expect("one torque");
        let (x, y) = tip(section(elements, 0.0, ea_factor), 0.0, &load);
        let (xr, yr) = arc_tip(l, th);
        out.push(CaseError {
            name: format!("end moment, {deg}° arc"),
            error: (x - xr).hypot(y - yr) / l,
        });
    }
    for k in [1.0, 2.0, 5.0, 10.0] {
        let p = k * ei / (l * l);
        let (x, y) = tip(
            section(elements, 0.0, ea_factor),
            0.0,
            &none.with_tip_force_n(0.0, -p),
        );
        let (xr, yr, _) = elastica_tip_load(k);
        out.push(CaseError {
            name: format!("tip load, PL²/EI = {k} (elastica)"),
            error: (x - xr * l).hypot(y - yr * l) / l,
        });
    }
    let w = 1e-3 * l * 8.0 * ei / l.powi(4);
    let (_, y) = tip(section(elements, w / 9.81, ea_factor), 9.81, &none);
    out.push(CaseError {
        name: "uniform load, δ = 1e-3 L (wL⁴/8EI)".into(),
        error: (-y / uniform_load_deflection(w, l, ei) - 1.0).abs(),
    });
    let p = 1e-3 * l * 3.0 * ei / l.powi(3);
    let (_, y) = tip(
        section(elements, 0.0, ea_factor),
        0.0,
        &none.with_tip_force_n(0.0, -p),
    );
    out.push(CaseError {
        name: "tip load, δ = 1e-3 L (PL³/3EI)".into(),
        error: (-y / tip_load_deflection(p, l, ei) - 1.0).abs(),
    });
    out
}
