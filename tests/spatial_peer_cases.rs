//! The spatial peer cases (`examples/spatial_peer/cases.rs`): their exact answers against
//! closed forms where one exists, and the JSON the peer script reads against the cases
//! (round trip through `ancf_suite::json`), and our spatial solver (`ancf_core::SpatialSolver`)
//! within 10⁻³ L of the exact answer on every case it can express.

#[path = "../examples/spatial_peer/cases.rs"]
#[allow(dead_code)]
mod cases;
#[path = "../examples/spatial_peer/ours.rs"]
#[allow(dead_code)]
mod ours;

use ancf_suite::json::Json;
use ancf_suite::spatial::quat_to_matrix;

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[test]
fn exact_answers_match_the_closed_forms() {
    let all = cases::all();
    let count = |g: &str| all.iter().filter(|c| c.group == g).count();
    assert_eq!(
        [count("a"), count("b"), count("c"), count("d")],
        [4, 5, 4, 48]
    );
    for c in &all {
        let p = c.exact.tip.position_m;
        assert!(p.iter().all(|x| x.is_finite()), "{}", c.name);
        match c.group {
            // Arc under a pure end moment: r₀ + (sin κL d₃ + (1 − cos κL) ê × d₃)/κ.
            "a" => {
                let e = norm(sub(p, cases::arc_tip_closed_form(&c.rod)));
                assert!(e < 1e-12, "{}: {e:e}", c.name);
                // A planar arc: the tip is at the chord length 2 sin(κL/2)/κ from the base.
                let m = norm(c.rod.tip_moment_n_m);
                let kappa = m / cases::EI;
                let chord = 2.0 * (0.5 * kappa * cases::L).sin().abs() / kappa;
                let d = norm(sub(p, c.rod.base_position_m));
                assert!((d - chord).abs() < 1e-12, "{}: {d} vs {chord}", c.name);
            }
            // Helix under a pure moment M = EI Ω m̂ (isotropic section): the tangent precesses
            // about m̂ at Ω, r(L) = (m̂·d₃) L m̂ + sin(ΩL)/Ω d₃⊥ + (1 − cos ΩL)/Ω m̂ × d₃⊥.
            "b" if c.name.starts_with("Love") => {
                let parse = |key: &str, end: &str| -> f64 {
                    let i = c.name.find(key).unwrap() + key.len();
                    let j = i + c.name[i..].find(end).unwrap();
                    c.name[i..j].parse().unwrap()
                };
                let omega = parse("Ω = ", " rad/m");
                let beta = parse("β = ", "°");
                let ratio = 1.0 / c.name.rsplit('/').next().unwrap().parse::<f64>().unwrap();
                let (rod, closed) = cases::love_helix(ratio, omega, beta);
                assert_eq!(rod, c.rod);
                let e = norm(sub(p, closed));
                assert!(e < 1e-12, "{}: {e:e}", c.name);
                // Love's helix needs the axial force (GJ ≠ EI).
                assert!(norm(c.rod.tip_force_n) > 1e-3, "{}", c.name);
            }
            "b" => {
                let m = c.rod.tip_moment_n_m;
                let omega = norm(m) / cases::EI;
                let mhat = [m[0] / norm(m), m[1] / norm(m), m[2] / norm(m)];
                let r0 = quat_to_matrix(&c.rod.base_orientation);
                let d3 = [r0[0][2], r0[1][2], r0[2][2]];
                let along = mhat.iter().zip(d3).map(|(a, b)| a * b).sum::<f64>();
                let perp = sub(d3, mhat.map(|x| along * x));
                let w = omega * cases::L;
                let mp = cross(mhat, perp);
                let exact: [f64; 3] = std::array::from_fn(|i| {
                    along * cases::L * mhat[i]
                        + w.sin() / omega * perp[i]
                        + (1.0 - w.cos()) / omega * mp[i]
                });
                let e = norm(sub(p, exact));
                assert!(e < 1e-12, "{}: {e:e}", c.name);
                // The helix is genuinely spatial (not an arc): the moment is not normal to d₃.
                assert!(along.abs() > 0.3, "{}", c.name);
            }
            // Weight pulls the pre-curved horizontal arm down (out of its plane).
            "c" => assert!(p[2] < -1e-3, "{}: {p:?}", c.name),
            _ => {}
        }
    }
    // The unpressurised robot hanging straight down stays straight (inextensible).
    let straight = cases::robot(false, 0.06, [[0.0; 3]; 2]).solve().unwrap();
    let e = norm(sub(
        straight.tip.position_m,
        [0.0, 0.0, -2.0 * cases::ROBOT_SECTION_M],
    ));
    assert!(e < 1e-12, "{e:e}");
    // Equal pressure in all three chambers cancels (120° apart): the same straight arm.
    let equal = cases::robot(false, 0.06, [[150.0; 3], [80.0; 3]])
        .solve()
        .unwrap();
    assert!(norm(sub(equal.tip.position_m, straight.tip.position_m)) < 1e-12);
}

#[test]
fn the_cases_file_round_trips() {
    let all = cases::all();
    let doc = Json::parse(&cases::to_json(&all)).unwrap();
    let items = doc.get("cases").and_then(Json::as_array).unwrap();
    assert_eq!(items.len(), all.len());
    let vec3 = |j: &Json| -> [f64; 3] {
        let a = j.as_array().unwrap();
        std::array::from_fn(|i| a[i].as_f64().unwrap())
    };
    for (c, j) in all.iter().zip(items) {
        assert_eq!(j.get("name").and_then(Json::as_str), Some(c.name.as_str()));
        assert_eq!(vec3(j.get("exact_tip_m").unwrap()), c.exact.tip.position_m);
        assert_eq!(vec3(j.get("tip_moment_n_m").unwrap()), c.rod.tip_moment_n_m);
        assert_eq!(vec3(j.get("gravity_m_s2").unwrap()), c.rod.gravity_m_s2);
        let rows = j.get("base_rotation").and_then(Json::as_array).unwrap();
        let r0 = quat_to_matrix(&c.rod.base_orientation);
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(vec3(row), r0[i]);
        }
        let sections = j.get("sections").and_then(Json::as_array).unwrap();
        for (s, js) in c.rod.sections.iter().zip(sections) {
            assert_eq!(vec3(js.get("moment_n_m").unwrap()), s.moment_n_m);
            assert_eq!(js.get("gj_n_m2").and_then(Json::as_f64), Some(s.gj_n_m2));
        }
    }
}

/// Cases where our solver misses the target today, with the bound it must stay within (so
/// the test fails if it gets worse, and if it starts meeting the target, to drop the entry).
/// None today: the full-circle arc (1.4·10⁻³ L with the Cayley joints) met it once the
/// chain's joints turned by the exact `exp` of their rotation vector.
const KNOWN_EXCEEDANCES: [(&str, f64); 0] = [];

/// The target: our solver's tip within 10⁻³ of the length of the exact answer on
/// every applicable case with a stable exact equilibrium (an unstable one may rightly be
/// left for another branch). Not applicable must be exactly the dead-moment helices.
#[test]
fn our_solver_is_within_1e3_of_the_length_on_every_applicable_case() {
    let all = cases::all();
    let mut not_applicable = Vec::new();
    let mut worst = 0.0f64;
    for c in &all {
        let m = match ours::map(c) {
            Ok(m) => m,
            Err(why) => {
                assert!(!why.is_empty());
                not_applicable.push(c.name.clone());
                continue;
            }
        };
        let o = ours::run(&m, None, 1).unwrap_or_else(|e| panic!("{}: {e}", c.name));
        assert_eq!(o.dof, 12 * c.rod.sections.len(), "{}", c.name);
        if !c.exact.stable {
            continue;
        }
        let e = norm(sub(o.tip_m, c.exact.tip.position_m)) / c.rod.length_m();
        eprintln!("{}: {e:.3e} L", c.name);
        match KNOWN_EXCEEDANCES.iter().find(|k| k.0 == c.name) {
            Some((_, bound)) => {
                assert!(e > 1e-3, "{}: {e:e} L now meets the target", c.name);
                assert!(e <= *bound, "{}: tip error {e:e} L", c.name);
            }
            None => {
                assert!(e <= 1e-3, "{}: tip error {e:e} L", c.name);
                worst = worst.max(e);
            }
        }
    }
    let helices: Vec<String> = all
        .iter()
        .filter(|c| c.group == "b")
        .map(|c| c.name.clone())
        .collect();
    assert_eq!(not_applicable, helices);
    eprintln!("worst tip error of our solver: {worst:e} L");
}

/// Where the mapping replaces a dead tip moment by a preferred curvature (the arcs), the
/// exact reference gives the same tip for both loads, and the mapped chambers make the
/// rod's body moment (`R₀ᵀ M`, or the section's own moment).
#[test]
fn the_mapping_is_the_same_load() {
    for c in cases::all() {
        let Ok(m) = ours::map(&c) else { continue };
        let r0 = quat_to_matrix(&c.rod.base_orientation);
        let mt = c.rod.tip_moment_n_m;
        let mb: [f64; 3] =
            std::array::from_fn(|j| r0[0][j] * mt[0] + r0[1][j] * mt[1] + r0[2][j] * mt[2]);
        let moments = m.robot.moments(&m.pressures_kpa).unwrap();
        for (k, s) in c.rod.sections.iter().enumerate() {
            let want = if norm(mt) > 0.0 { mb } else { s.moment_n_m };
            let got = [moments[k][0], moments[k][1], moments[k][2]];
            assert!(
                norm(sub(got, want)) <= 1e-12 * norm(want).max(1e-3),
                "{}: {got:?} vs {want:?}",
                c.name
            );
        }
        if norm(mt) > 0.0 {
            let mut rod = c.rod.clone();
            rod.tip_moment_n_m = [0.0; 3];
            for s in &mut rod.sections {
                s.moment_n_m = mb;
            }
            let p = rod.solve().unwrap().tip.position_m;
            let e = norm(sub(p, c.exact.tip.position_m));
            assert!(e < 1e-12, "{}: {e:e}", c.name);
        }
    }
}

/// The warm solves the example times (from the previous pressure set on the same robot)
/// reach the cold solve's equilibrium on every stable robot case.
#[test]
fn warm_solves_reach_the_cold_equilibrium() {
    let all = cases::all();
    let robots: Vec<&cases::Case> = all.iter().filter(|c| c.group == "d").collect();
    let mut checked = 0;
    for pair in robots.windows(2) {
        let (prev, c) = (pair[0], pair[1]);
        if prev.rod.payload_kg != c.rod.payload_kg
            || prev.rod.base_orientation != c.rod.base_orientation
            || !c.exact.stable
        {
            continue;
        }
        let (mp, m) = (ours::map(prev).unwrap(), ours::map(c).unwrap());
        let o = ours::run(&m, Some(&mp.pressures_kpa), 1).unwrap();
        let warm = o.warm_tip_m.expect("a warm solve");
        let e = norm(sub(warm, o.tip_m));
        assert!(e < 1e-9, "{}: warm {warm:?} vs cold {:?}", c.name, o.tip_m);
        checked += 1;
    }
    // 2 mountings × 3 payloads × 7 successors, less the two unstable cases.
    assert_eq!(checked, 40);
}
