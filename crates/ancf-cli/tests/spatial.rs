//! `ancf forward` on spatial robot files: text and JSON, a closed form (weightless arcs in
//! the plane the chamber's angle dictates), the planar CLI on a planar-equivalent spatial
//! robot, and the refusals.

mod common;
use common::{ancf, json, stderr, stdout, vec3, write_scratch};

fn example() -> String {
    common::example("robots/spatial-three-chamber.toml")
}

fn paper() -> String {
    common::example("robots/paper.toml")
}

use serde_json::Value;

/// Tip of two arcs in one plane (curvatures `k1`, `k2` over lengths `l1`, `l2`), in the
/// plane's coordinates: `(u, w)`, `u` along the bending direction, `w` along the base
/// tangent.
fn two_arcs(k1: f64, l1: f64, k2: f64, l2: f64) -> (f64, f64) {
    let arc = |k: f64, l: f64, phi0: f64| {
        if k == 0.0 {
            (l * phi0.sin(), l * phi0.cos())
        } else {
            (
                (phi0.cos() - (phi0 + k * l).cos()) / k,
                ((phi0 + k * l).sin() - phi0.sin()) / k,
            )
        }
    };
    let (u1, w1) = arc(k1, l1, 0.0);
    let (u2, w2) = arc(k2, l2, k1 * l1);
    (u1 + u2, w1 + w2)
}

/// Tip error bound against the arcs, m: the strains are exact (constant curvature is the
/// `P₀` mode), what is left is the solver's kinematic chain (`ancf_core::SPATIAL_LINKS`
/// links per section, joints turning by the exact `exp`; `spatial-formulation.md` reports
/// 7.3·10⁻⁷ m at worst on weightless arcs, 8·10⁻⁶ m with the earlier Cayley chain).
const ARC_BOUND_M: f64 = 2e-5;

#[test]
fn weightless_arm_bends_into_the_arc_its_chambers_angle_dictates() {
    let text = std::fs::read_to_string(example()).unwrap().replace(
        "gravity_m_s2 = [0.0, 0.0, -9.81]",
        "gravity_m_s2 = [0.0, 0.0, 0.0]",
    );
    let robot = write_scratch("weightless.toml", &text);
    let robot = robot.to_str().unwrap();
    let (ei1, ei2, s1, s2, l) = (0.0231, 0.0184, 1.23e-6, 1.44e-6, 0.1528);
    let mut worst: f64 = 0.0;
    // (chamber index within a section, p1 kPa, p2 kPa): one section or both, every angle.
    for (j, p1, p2) in [
        (0usize, 200.0, 0.0),
        (1, 150.0, 0.0),
        (2, 80.0, 120.0),
        (1, 0.0, 175.0),
    ] {
        let mut p = [0.0; 6];
        p[j] = p1;
        p[3 + j] = p2;
        let arg = format!("--pressures-kpa={}", p.map(|v| v.to_string()).join(","));
        let r = json(&["forward", "--robot", robot, &arg, "--json"]);
        let tip = vec3(&r["tip_m"]);
        let alpha = (120.0 * j as f64).to_radians();
        let (u, w) = two_arcs(1e3 * p1 * s1 / ei1, l, 1e3 * p2 * s2 / ei2, l);
        // Base frame of the default orientation: d₁ = +x, d₂ = −y, d₃ = −z; the arm bends
        // away from the chamber, towards −(cos α d₁ + sin α d₂).
        let b = [-alpha.cos(), alpha.sin(), 0.0];
        let want = [u * b[0], u * b[1], -w];
        let err = (0..3).map(|k| (tip[k] - want[k]).abs()).fold(0.0, f64::max);
        worst = worst.max(err);
        for k in 0..3 {
            assert!(
                (tip[k] - want[k]).abs() < ARC_BOUND_M,
                "chamber {j}, {p1}/{p2} kPa: tip {tip:?}, arcs {want:?}"
            );
        }
        assert_eq!(r["stable"], Value::Bool(true));
        assert_eq!(r["negative_pivots"], 0);
        // The tip tangent is the arcs' end tangent.
        let rot = &r["tip_rotation"];
        let phi = 1e3 * (p1 * s1 / ei1 + p2 * s2 / ei2) * l;
        let d3 = [0, 1, 2].map(|i| rot[i][2].as_f64().unwrap());
        let want_d3 = [phi.sin() * b[0], phi.sin() * b[1], -phi.cos()];
        for k in 0..3 {
            assert!(
                (d3[k] - want_d3[k]).abs() < ARC_BOUND_M / l,
                "{d3:?} {want_d3:?}"
            );
        }
        // The quaternion is that matrix.
        let q = vec3(&Value::Array(
            r["tip_quaternion"].as_array().unwrap()[1..].to_vec(),
        ));
        let w0 = r["tip_quaternion"][0].as_f64().unwrap();
        let m02 = 2.0 * (q[0] * q[2] + w0 * q[1]);
        assert!((m02 - rot[0][2].as_f64().unwrap()).abs() < 1e-12);
    }
    eprintln!("spatial tip against the arcs: {worst:.3e} m at most");
}

/// A spatial robot with the paper's sections as two opposite chambers (180°: chamber 1,
/// 0°: chamber 2), turned so that it bends in the x–y plane under gravity along −y.
const PLANAR_EQUIVALENT: &str = "dimensions = 3
gravity_m_s2 = [0.0, -9.81, 0.0]
[base]
# d1 = +x, d2 = +z, d3 = -y (hanging down in the x-y plane).
orientation_zyx_deg = [0.0, 0.0, 90.0]
[[section]]
length_m = 0.1528
ei_n_m2 = 0.0231
linear_density_kg_m = 0.5
max_pressure_kpa = 200.0
[[section.chamber]]
angle_deg = 180.0
coefficient_m3 = 1.23e-6
[[section.chamber]]
angle_deg = 0.0
coefficient_m3 = 1.36e-6
[[section]]
length_m = 0.1528
ei_n_m2 = 0.0184
linear_density_kg_m = 0.5
max_pressure_kpa = 200.0
[[section.chamber]]
angle_deg = 180.0
coefficient_m3 = 1.44e-6
[[section.chamber]]
angle_deg = 0.0
coefficient_m3 = 1.51e-6
";

/// Largest planar/spatial tip distance allowed, m: 10⁻³ of the 0.3056 m arm, the accuracy
/// target each formulation meets against the exact rod. The difference is the two
/// discretisations': the planar ANCF model (4 cubic elements per section, the paper's
/// element energy, a stiff-but-finite EA) against the spatial strain model (P₀…P₃ Legendre
/// strains, `SPATIAL_LINKS` links per section, inextensible). Measured with the earlier
/// 8-link Cayley chain: 1.0·10⁻⁴ m (3.3·10⁻⁴ L), at −120/180 kPa with 30 g.
const PLANAR_BOUND_M: f64 = 1e-3 * 0.3056;

#[test]
fn planar_equivalent_spatial_robot_matches_the_planar_forward() {
    let robot = write_scratch("planar-equivalent.toml", PLANAR_EQUIVALENT);
    let robot = robot.to_str().unwrap();
    let mut worst: f64 = 0.0;
    for (p1, p2, payload) in [
        (200.0f64, 0.0f64, 0.0),
        (150.0, -100.0, 0.0),
        (-120.0, 180.0, 0.03),
        (0.0, 0.0, 0.05),
        (60.0, 60.0, 0.02),
    ] {
        let planar_p = format!("--pressures-kpa={p1},{p2}");
        let spatial = [p1.max(0.0), (-p1).max(0.0), p2.max(0.0), (-p2).max(0.0)];
        let spatial_p = format!(
            "--pressures-kpa={}",
            spatial.map(|v| v.to_string()).join(",")
        );
        let pay = format!("--payload-kg={payload}");
        let a = json(&["forward", "--robot", &paper(), &planar_p, &pay, "--json"]);
        let b = json(&["forward", "--robot", robot, &spatial_p, &pay, "--json"]);
        let (x, y) = (
            a["tip"]["x_m"].as_f64().unwrap(),
            a["tip"]["y_m"].as_f64().unwrap(),
        );
        let t = vec3(&b["tip_m"]);
        assert!(t[2].abs() < 1e-12, "out of plane: {t:?}");
        let d = ((t[0] - x).powi(2) + (t[1] - y).powi(2)).sqrt();
        worst = worst.max(d);
        assert!(
            d < PLANAR_BOUND_M,
            "{p1},{p2} kPa, {payload} kg: planar ({x}, {y}), spatial {t:?}"
        );
        assert_eq!(a["stable"], b["stable"]);
    }
    eprintln!("planar vs spatial tip: {worst:.3e} m at most");
}

#[test]
fn text_report_and_svg() {
    let svg = common::scratch("spatial.svg");
    let o = ancf(&[
        "forward",
        "--robot",
        &example(),
        "--pressures-kpa=0,100,100,0,0,150",
        "--payload-kg=0.02",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for want in [
        "spatial, 2 sections (3+3 chambers)",
        "tip        x = ",
        "           z = ",
        "quaternion [w, x, y, z]",
        "stable",
        "backbone",
    ] {
        assert!(text.contains(want), "{want}: {text}");
    }
    let s = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(
        s.matches("<polyline").count(),
        6,
        "two sections in three panels"
    );
    for name in ["x–z", "y–z", "x–y"] {
        assert!(s.contains(name), "{name}");
    }
    assert!(!s.contains("NaN") && !s.contains("inf"));
    // JSON and text agree on the tip.
    let r = json(&[
        "forward",
        "--robot",
        &example(),
        "--pressures-kpa=0,100,100,0,0,150",
        "--payload-kg=0.02",
        "--json",
    ]);
    let t = vec3(&r["tip_m"]);
    assert!(text.contains(&format!("x = {:+.6} m", t[0])), "{text}");
    assert_eq!(r["dimensions"], 3);
    assert_eq!(
        r["backbone_m"].as_array().unwrap().len(),
        2 + 2 * ancf_core::SPATIAL_LINKS,
        "clamp, base plate end, every link end of each section (no plates)"
    );
    // The backbone's last point is the tip.
    assert_eq!(vec3(r["backbone_m"].as_array().unwrap().last().unwrap()), t);
}

#[test]
fn bad_input_is_refused_in_one_line_and_writes_nothing() {
    let svg = common::scratch("refused.svg");
    let svg = svg.to_str().unwrap();
    let ex = example();
    let cases: [(&[&str], &str); 6] = [
        (&["--pressures-kpa=-1,0,0,0,0,0"], "chamber 1 has -1 kPa"),
        (
            &["--pressures-kpa=1,0,0,0,0"],
            "5 values given for a spatial robot with 6 chambers",
        ),
        (
            &["--pressures-kpa=0,0,0,0,0,250"],
            "above its section's max_pressure_kpa",
        ),
        (&["--pressures-kpa=0,0,0,0,0,nan"], "chamber 6"),
        (
            &["--torques-n-m=0.1,0.1"],
            "--torques-n-m is for planar robots",
        ),
        (
            &["--pressures-kpa=0,0,0,0,0,0", "--base-angle-deg=0"],
            "--base-angle-deg is for planar robots",
        ),
    ];
    for (extra, want) in cases {
        let mut args = vec!["forward", "--robot", &ex, "--svg", svg];
        args.extend_from_slice(extra);
        let o = ancf(&args);
        assert!(!o.status.success());
        let e = stderr(&o);
        assert!(e.contains(want), "{want}: {e}");
        assert_eq!(e.trim_end().lines().count(), 1, "{e}");
        assert!(stdout(&o).is_empty());
        assert!(!std::path::Path::new(svg).exists(), "{want}: SVG written");
    }
    // A spatial file where a planar-only command reads robots.
    let o = ancf(&["workspace", "--robot", &ex]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("spatial robot file (dimensions = 3)"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn stable_in_the_plane_but_not_out_of_it() {
    // The case: the horizontal arm, both sections' chamber 1 at 200 kPa bending it
    // up, 60 g: the planar solver finds it stable; the spatial tangent (GJ = EI/1.5) has
    // one negative pivot (it tips sideways). Same in-plane equilibrium within the bound.
    let text = std::fs::read_to_string(example()).unwrap().replace(
        "orientation_quaternion = [0.0, 1.0, 0.0, 0.0]",
        // Ry(90°): d₃ = +x, d₁ = −z, so chamber 1 (0°) bends towards +z.
        "orientation_zyx_deg = [0.0, 90.0, 0.0]",
    );
    let robot = write_scratch("horizontal.toml", &text);
    let s = json(&[
        "forward",
        "--robot",
        robot.to_str().unwrap(),
        "--pressures-kpa=200,0,0,200,0,0",
        "--payload-kg=0.06",
        "--json",
    ]);
    assert_eq!(s["stable"], Value::Bool(false));
    assert_eq!(s["negative_pivots"], 1);
    // The planar reference: the accurate formulation at 16 elements per section (the
    // paper formulation at 4 is 4.4e-4 m off here, 1.5e-3 L: this heavily loaded case is
    // its worst; the accurate one at 16 elements is 4.6e-5 m from the spatial tip).
    let accurate = format!(
        "formulation = \"accurate\"\n{}",
        std::fs::read_to_string(paper())
            .unwrap()
            .replace("elements = 4", "elements = 16")
    );
    let planar = write_scratch("accurate16.toml", &accurate);
    let p = json(&[
        "forward",
        "--robot",
        planar.to_str().unwrap(),
        "--pressures-kpa=200,200",
        "--payload-kg=0.06",
        "--base-angle-deg=0",
        "--json",
    ]);
    assert_eq!(p["stable"], Value::Bool(true));
    let t = vec3(&s["tip_m"]);
    let (x, y) = (
        p["tip"]["x_m"].as_f64().unwrap(),
        p["tip"]["y_m"].as_f64().unwrap(),
    );
    // Planar (x, y) is spatial (x, z) here (the spatial chamber-1 coefficient is the
    // planar chamber 1's, 1.23e-6 and 1.44e-6 m³).
    let d = ((t[0] - x).powi(2) + (t[2] - y).powi(2)).sqrt();
    assert!(d < PLANAR_BOUND_M, "{t:?} {x} {y}");
    assert!(t[1].abs() < 1e-12);
    let o = ancf(&[
        "forward",
        "--robot",
        robot.to_str().unwrap(),
        "--pressures-kpa=200,0,0,200,0,0",
        "--payload-kg=0.06",
    ]);
    assert!(
        stdout(&o).contains("NOT stable (1 unstable mode)"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn plates_are_drawn_and_listed() {
    let text = std::fs::read_to_string(example()).unwrap().replacen(
        "max_pressure_kpa = 200.0",
        "max_pressure_kpa = 200.0\nplate_length_m = 0.011\nplate_mass_kg = 0.01",
        1,
    );
    let robot = write_scratch("plates.toml", &text);
    let svg = common::scratch("plates.svg");
    let r = json(&[
        "forward",
        "--robot",
        robot.to_str().unwrap(),
        "--pressures-kpa=150,0,0,0,0,0",
        "--json",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    let b = r["backbone_m"].as_array().unwrap();
    // Clamp, base plate end, section 1's links, its plate end, section 2's links.
    let links = ancf_core::SPATIAL_LINKS;
    assert_eq!(b.len(), 2 + links + 1 + links);
    // The plate is straight along the section's end tangent, 0.011 m long.
    let (p9, p10) = (vec3(&b[1 + links]), vec3(&b[2 + links]));
    let d = ((0..3).map(|k| (p10[k] - p9[k]).powi(2)).sum::<f64>()).sqrt();
    assert!((d - 0.011).abs() < 1e-12, "{d}");
    let s = std::fs::read_to_string(&svg).unwrap();
    assert_eq!(s.matches("<polyline").count(), 6);
}
