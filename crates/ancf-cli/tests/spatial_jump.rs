//! `ancf track` on a spatial robot reports branch jumps as the planar track does: the
//! horizontal arm's vertical circle (the core tests' arm, written as a robot file) jumps at
//! its point 35 — status `branch-jump` in the CSV and the JSON, a warning on stderr, the
//! count in the summary, exit 1 unless `--allow-branch-jumps`. Independent: `ancf forward`
//! at the two neighbouring rows' pressures gives backbones centimetres apart for targets
//! 0.79 mm apart; the shipped circle has no jump.

mod common;
use common::{ancf, example, json, scratch, stderr, stdout, vec3, write_scratch};

/// The core tests' horizontal arm: plates, base offset, GJ = EI/1.5 (the default).
fn robot() -> String {
    let h = 0.5f64.sqrt();
    let mut text = format!(
        "dimensions = 3\n[base]\norientation_quaternion = [{h}, 0.0, {h}, 0.0]\noffset_m = 0.011\n"
    );
    for (ei, s) in [(0.0231, 1.3e-6), (0.0184, 1.45e-6)] {
        text.push_str(&format!(
            "[[section]]\nlength_m = 0.1528\nei_n_m2 = {ei}\nlinear_density_kg_m = 0.5\nmax_pressure_kpa = 200.0\nplate_length_m = 0.011\nplate_mass_kg = 0.010\n"
        ));
        for a in [0.0, 120.0, 240.0] {
            text.push_str(&format!(
                "[[section.chamber]]\nangle_deg = {a}\ncoefficient_m3 = {s}\n"
            ));
        }
    }
    write_scratch("horizontal.toml", &text)
        .to_str()
        .unwrap()
        .to_string()
}

fn forward(robot: &str, p: &[f64]) -> serde_json::Value {
    let list = p.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    json(&[
        "forward",
        "--robot",
        robot,
        &format!("--pressures-kpa={list}"),
        "--payload-kg=0.03",
        "--json",
    ])
}

/// Points 0..=40 of the vertical 1.5 cm circle 8 mm closer to the base than the straight
/// tip (the tip from `ancf forward` at zero pressure); point k is on line k + 2.
fn trajectory(robot: &str) -> (String, Vec<[f64; 3]>) {
    let tip = vec3(&forward(robot, &[0.0; 6])["tip_m"]);
    let mut text = String::from("x_m,y_m,z_m\n");
    let mut targets = Vec::new();
    for k in 0..=40 {
        let a = 0.5 + 2.0 * std::f64::consts::PI * k as f64 / 120.0;
        let t = [
            tip[0] - 0.008,
            tip[1] + 0.015 * a.cos(),
            tip[2] + 0.015 * a.sin(),
        ];
        text.push_str(&format!("{},{},{}\n", t[0], t[1], t[2]));
        targets.push(t);
    }
    let path = write_scratch("vertical-circle.csv", &text);
    (path.to_str().unwrap().to_string(), targets)
}

#[test]
fn the_known_jump_is_reported_and_fails_unless_allowed() {
    let robot = robot();
    let (traj, targets) = trajectory(&robot);
    let out = scratch("jump-pressures.csv");
    let _ = std::fs::remove_file(&out);
    let args = [
        "track",
        &traj,
        "--robot",
        &robot,
        "--payload-kg=0.03",
        "-o",
        out.to_str().unwrap(),
    ];
    let o = ancf(&args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(
            "1 of 41 points need a branch jump (line 37; --allow-branch-jumps accepts them)"
        ),
        "{err}"
    );
    assert!(
        err.contains(":37: target (")
            && err
                .contains("m: branch jump: from the previous point reached, the pressures changed"),
        "{err}"
    );
    // Everything was written before the exit status: the row's status column says it.
    let text = std::fs::read_to_string(&out).unwrap();
    let rows: Vec<Vec<String>> = text
        .lines()
        .skip(2)
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 41);
    for (k, r) in rows.iter().enumerate() {
        let want = if k == 35 { "branch-jump" } else { "ok" };
        assert_eq!(r[12], want, "point {k}");
    }
    assert!(stdout(&o).contains("result     40 ok, 1 branch jump, 0 unreachable, 0 failed"));

    // Accepted with the flag; the drawing marks the jump at the tip reached there, in each
    // of its three views (the tip read back from the CSV row), and counts it in its title.
    let svg = scratch("jump.svg");
    let mut allowed = args.to_vec();
    allowed.push("--allow-branch-jumps");
    allowed.extend(["--svg", svg.to_str().unwrap()]);
    let o = ancf(&allowed);
    assert!(o.status.success(), "{}", stderr(&o));
    let drawing = std::fs::read_to_string(&svg).unwrap();
    assert!(drawing.contains("1 branch jump"), "title");
    assert!(drawing.contains("orange dots: branch jumps"), "legend");
    let tip: Vec<f64> = rows[35][9..12].iter().map(|x| x.parse().unwrap()).collect();
    let mut views = 0;
    for g in drawing.split("<g data-view=").skip(1) {
        let attr = |name: &str| -> Vec<f64> {
            let at = g.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
            g[at..][..g[at..].find('"').unwrap()]
                .split(',')
                .map(|x| x.parse().unwrap())
                .collect()
        };
        let (scale, mid, px) = (
            attr("data-scale-px-per-m")[0],
            attr("data-centre-m"),
            attr("data-centre-px"),
        );
        let name = &g[1..][..g[1..].find('"').unwrap()];
        let (h, v) = match name {
            "x–z" => (0, 2),
            "y–z" => (1, 2),
            "x–y" => (0, 1),
            other => panic!("view {other}"),
        };
        let dots: Vec<(f64, f64)> = g
            .split(r#"<circle class="branch-jump" cx=""#)
            .skip(1)
            .map(|d| {
                let cx: f64 = d[..d.find('"').unwrap()].parse().unwrap();
                let rest = &d[d.find(r#"cy=""#).unwrap() + 4..];
                (cx, rest[..rest.find('"').unwrap()].parse().unwrap())
            })
            .collect();
        assert_eq!(dots.len(), 1, "one jump per view");
        let want = (
            px[0] + scale * (tip[h] - mid[0]),
            px[1] - scale * (tip[v] - mid[1]),
        );
        assert!(
            (dots[0].0 - want.0).abs() < 0.01 && (dots[0].1 - want.1).abs() < 0.01,
            "view {name}: {:?} against {want:?}",
            dots[0]
        );
        views += 1;
    }
    assert_eq!(views, 3);

    // The JSON: the row's status and reason, the summary's count and lines.
    let v = json(&[
        "track",
        &traj,
        "--robot",
        &robot,
        "--payload-kg=0.03",
        "--json",
        "--allow-branch-jumps",
    ]);
    let points = v["points"].as_array().unwrap();
    assert_eq!(points[35]["status"], "branch-jump");
    assert!(points[35]["reason"]
        .as_str()
        .unwrap()
        .contains("would jump here"));
    assert_eq!(points[34]["status"], "ok");
    assert_eq!(v["summary"]["branch_jumps"], 1);
    assert_eq!(v["summary"]["first_branch_jump_lines"][0], 37);
    assert_eq!(v["summary"]["ok"], 40);

    // Independent: the forward command at the two neighbouring answers' pressures.
    let p = |k: usize| -> Vec<f64> { rows[k][3..9].iter().map(|x| x.parse().unwrap()).collect() };
    let (a, b) = (forward(&robot, &p(34)), forward(&robot, &p(35)));
    let d = |x: [f64; 3], y: [f64; 3]| {
        ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
    };
    assert!(d(vec3(&a["tip_m"]), targets[34]) < 1e-8);
    assert!(d(vec3(&b["tip_m"]), targets[35]) < 1e-8);
    let gap = a["backbone_m"]
        .as_array()
        .unwrap()
        .iter()
        .zip(b["backbone_m"].as_array().unwrap())
        .map(|(x, y)| d(vec3(x), vec3(y)))
        .fold(0.0f64, f64::max);
    let step = d(targets[34], targets[35]);
    assert!(
        gap > 20.0 * step,
        "backbones {gap} m apart for a {step} m step"
    );
}

/// A second jump, found by the test: a 3 cm circle at z = −0.29 m under the shipped robot
/// starting on +x, a mirror plane of the chambers (the shipped circle starts 5° off it for
/// this reason). The cold first point uses chambers 5 and 6 alike; at point 5 that branch
/// ends and chamber 6 drops from 91 kPa to 0 while chamber 3 rises to 55 kPa, for a target
/// step of 0.94 mm. Independent: `ancf forward` at the two rows' pressures.
#[test]
fn a_circle_from_a_mirror_plane_jumps_off_it() {
    let robot = example("robots/spatial-three-chamber.toml");
    let mut text = String::from("x_m,y_m,z_m\n");
    let mut targets = Vec::new();
    for i in 0..20 {
        let a = i as f64 / 200.0 * std::f64::consts::TAU;
        let t = [0.03 * a.cos(), 0.03 * a.sin(), -0.29];
        text.push_str(&format!("{},{},{}\n", t[0], t[1], t[2]));
        targets.push(t);
    }
    let traj = write_scratch("mirror-circle.csv", &text);
    let v = json(&[
        "track",
        traj.to_str().unwrap(),
        "--robot",
        &robot,
        "--json",
        "--allow-branch-jumps",
    ]);
    assert_eq!(v["summary"]["branch_jumps"], 1);
    assert_eq!(v["summary"]["first_branch_jump_lines"][0], 7);
    let points = v["points"].as_array().unwrap();
    let p = |k: usize| -> Vec<f64> {
        points[k]["pressures_kpa"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let list = |p: &[f64]| p.iter().map(f64::to_string).collect::<Vec<_>>().join(",");
    let fw = |p: &[f64]| {
        json(&[
            "forward",
            "--robot",
            &robot,
            &format!("--pressures-kpa={}", list(p)),
            "--json",
        ])
    };
    let (a, b) = (fw(&p(4)), fw(&p(5)));
    let d = |x: [f64; 3], y: [f64; 3]| {
        ((x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2) + (x[2] - y[2]).powi(2)).sqrt()
    };
    assert!(d(vec3(&a["tip_m"]), targets[4]) < 1e-8);
    assert!(d(vec3(&b["tip_m"]), targets[5]) < 1e-8);
    let changed = p(4)
        .iter()
        .zip(p(5))
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    let gap = a["backbone_m"]
        .as_array()
        .unwrap()
        .iter()
        .zip(b["backbone_m"].as_array().unwrap())
        .map(|(x, y)| d(vec3(x), vec3(y)))
        .fold(0.0f64, f64::max);
    let step = d(targets[4], targets[5]);
    println!(
        "mirror circle, point 4 -> 5: step {:.2} mm, pressures change by {changed:.1} kPa, backbones {:.2} mm apart",
        step * 1e3,
        gap * 1e3
    );
    assert!(changed > 50.0, "{changed} kPa");
    assert!(
        gap > 20.0 * step,
        "backbones {gap} m apart for a {step} m step"
    );
}

#[test]
fn the_shipped_circle_has_no_jump() {
    let v = json(&[
        "track",
        &example("trajectories/spatial-circle.csv"),
        "--robot",
        &example("robots/spatial-three-chamber.toml"),
        "--json",
    ]);
    assert_eq!(v["summary"]["branch_jumps"], 0);
    assert_eq!(v["summary"]["ok"], 37);
    assert!(v["points"]
        .as_array()
        .unwrap()
        .iter()
        .all(|p| p["status"] == "ok"));
}
