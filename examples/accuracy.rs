//! Accuracy of the ANCF solver against independent references (README "Accuracy"):
//! exact circular arcs under end moments, the exact tip-loaded elastica, and the
//! small-deflection cantilever formulas, for 4 and 8 elements.
//!
//! `cargo run --release --example accuracy [-- --ea-factor F]` prints a Markdown table of
//! tip errors over the length. `--ea-factor` replaces the default rule `EA = F · EI / l²`.

use ancf_core::{Base, Load, Robot, Section, Solver, DEFAULT_EA_FACTOR};
use ancf_suite::{arc_tip, elastica_tip_load, tip_load_deflection, uniform_load_deflection};

const L: f64 = 0.1528;
const EI: f64 = 0.0231;

fn section(elements: usize, rho: f64, ea_factor: f64) -> Section<f64> {
    let l = L / elements as f64;
    Section::new(L, elements, EI, rho, [1.23e-6, -1.36e-6], 200e3)
        .with_ea_n(ea_factor * EI / (l * l))
}

fn robot(s: Section<f64>, gravity: f64) -> Robot<f64> {
    Robot::new(
        &[s],
        Base {
            angle_rad: 0.0,
            offset_m: 0.0,
        },
        gravity,
    )
    .expect("valid robot")
}

fn tip(r: &Robot<f64>, load: &Load<f64>) -> (f64, f64) {
    let s = Solver::<f64, 65>::new(r)
        .expect("fits")
        .solve(load)
        .expect("converges");
    let t = s.tip();
    (t.x_m, t.y_m)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let factor = args
        .iter()
        .position(|a| a == "--ea-factor")
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse::<f64>().expect("--ea-factor takes a number"))
        .unwrap_or(DEFAULT_EA_FACTOR);
    println!("EA = {factor} · EI / l²; errors are |tip − reference| / L (small-deflection rows: relative deflection error)\n");
    println!("| case | 4 elements | 8 elements |");
    println!("|---|---|---|");
    let mut worst8: f64 = 0.0;
    let mut row = |name: String, f: &dyn Fn(usize) -> f64| {
        let (e4, e8) = (f(4), f(8));
        worst8 = worst8.max(e8);
        println!("| {name} | {e4:.2e} | {e8:.2e} |");
    };
    for deg in [90.0f64, 180.0, 270.0] {
        row(format!("end moment, {deg}° arc"), &|n| {
            let r = robot(section(n, 0.0, factor), 0.0);
            let th = deg.to_radians();
            let (x, y) = tip(&r, &Load::from_torques(&[EI * th / L]).unwrap());
            let (xr, yr) = arc_tip(L, th);
            ((x - xr).hypot(y - yr)) / L
        });
    }
    for k in [1.0, 2.0, 5.0, 10.0] {
        row(format!("tip load, PL²/EI = {k}"), &|n| {
            let r = robot(section(n, 0.0, factor), 0.0);
            let p = k * EI / (L * L);
            let (x, y) = tip(
                &r,
                &Load::from_torques(&[0.0])
                    .unwrap()
                    .with_tip_force_n(0.0, -p),
            );
            let (xr, yr, _) = elastica_tip_load(k);
            ((x - xr * L).hypot(y - yr * L)) / L
        });
    }
    row("uniform load, δ = 1e-3 L (wL⁴/8EI)".into(), &|n| {
        let w = 1e-3 * L * 8.0 * EI / L.powi(4);
        let r = robot(section(n, w / 9.81, factor), 9.81);
        let (_, y) = tip(&r, &Load::from_torques(&[0.0]).unwrap());
        (-y / uniform_load_deflection(w, L, EI) - 1.0).abs()
    });
    row("tip load, δ = 1e-3 L (PL³/3EI)".into(), &|n| {
        let p = 1e-3 * L * 3.0 * EI / L.powi(3);
        let r = robot(section(n, 0.0, factor), 9.81);
        let (_, y) = tip(
            &r,
            &Load::from_torques(&[0.0])
                .unwrap()
                .with_tip_force_n(0.0, -p),
        );
        (-y / tip_load_deflection(p, L, EI) - 1.0).abs()
    });
    println!("\nworst with 8 elements: {worst8:.2e}");
}
