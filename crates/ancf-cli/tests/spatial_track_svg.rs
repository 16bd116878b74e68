//! `ancf track --svg` on a spatial robot: the drawing is well-formed XML with the three
//! projection panels, its reached-tip polylines map back (through each panel's stated
//! mapping) onto the pressure CSV's tips within the drawing's resolution, unreachable
//! targets are ringed where they are, and a long trajectory makes a bounded drawing.

mod common;
use common::{ancf, scratch, stderr, write_scratch};

fn robot() -> String {
    common::example("robots/spatial-three-chamber.toml")
}

/// A minimal well-formedness check: tags nest and close, attributes are quoted, no stray
/// `<` or `&` in text.
fn assert_well_formed(svg: &str) {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = svg;
    while let Some(i) = rest.find('<') {
        let text = &rest[..i];
        assert!(!text.contains('>'), "stray > in text {text:?}");
        for (k, _) in text.match_indices('&') {
            let ent = &text[k..];
            assert!(
                ["&amp;", "&lt;", "&gt;", "&quot;", "&apos;"]
                    .iter()
                    .any(|e| ent.starts_with(e)),
                "bare & in {text:?}"
            );
        }
        let end = rest[i..].find('>').expect("tag closes") + i;
        let tag = &rest[i + 1..end];
        rest = &rest[end + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(
                stack.pop().as_deref(),
                Some(name.trim()),
                "mismatched </{name}>"
            );
            continue;
        }
        let self_closing = tag.ends_with('/');
        let body = tag.trim_end_matches('/');
        let name = body.split_whitespace().next().expect("tag name");
        // Attributes: name="value" pairs, quotes balanced.
        let attrs = &body[name.len()..];
        assert_eq!(
            attrs.matches('"').count() % 2,
            0,
            "unbalanced quotes in <{tag}>"
        );
        assert!(!attrs.contains('<'), "< in attributes of <{tag}>");
        if !self_closing {
            stack.push(name.to_string());
        }
    }
    assert!(rest.trim().is_empty(), "text after the root: {rest:?}");
    assert!(stack.is_empty(), "unclosed: {stack:?}");
}

fn attr<'a>(tag: &'a str, name: &str) -> &'a str {
    let key = format!(" {name}=\"");
    let i = tag.find(&key).unwrap_or_else(|| panic!("{name} in {tag}")) + key.len();
    let j = tag[i..].find('"').unwrap() + i;
    &tag[i..j]
}

fn pair(s: &str) -> (f64, f64) {
    let (a, b) = s.split_once(',').unwrap();
    (a.parse().unwrap(), b.parse().unwrap())
}

/// One panel: its name, mapping, and the elements in it.
struct Panel {
    name: String,
    scale: f64,
    centre_m: (f64, f64),
    centre_px: (f64, f64),
    body: String,
}

impl Panel {
    /// px → m in this panel's two axes.
    fn to_m(&self, (x, y): (f64, f64)) -> (f64, f64) {
        (
            self.centre_m.0 + (x - self.centre_px.0) / self.scale,
            self.centre_m.1 - (y - self.centre_px.1) / self.scale,
        )
    }

    /// The points of every polyline of class `class`, in metres, one list per polyline.
    fn polylines(&self, class: &str) -> Vec<Vec<(f64, f64)>> {
        self.body
            .lines()
            .filter(|l| l.starts_with(&format!("<polyline class=\"{class}\"")))
            .map(|l| {
                attr(l, "points")
                    .split(' ')
                    .map(|p| self.to_m(pair(p)))
                    .collect()
            })
            .collect()
    }

    /// The centres of the circles of class `class`, m.
    fn circles(&self, class: &str) -> Vec<(f64, f64)> {
        self.body
            .lines()
            .filter(|l| l.starts_with(&format!("<circle class=\"{class}\"")))
            .map(|l| {
                self.to_m((
                    attr(l, "cx").parse().unwrap(),
                    attr(l, "cy").parse().unwrap(),
                ))
            })
            .collect()
    }
}

fn panels(svg: &str) -> Vec<Panel> {
    svg.split("<g ")
        .skip(1)
        .map(|chunk| {
            let head_end = chunk.find('>').unwrap();
            let head = format!(" {}", &chunk[..head_end]);
            let body_end = chunk.find("</g>").unwrap();
            Panel {
                name: attr(&head, "data-view").to_string(),
                scale: attr(&head, "data-scale-px-per-m").parse().unwrap(),
                centre_m: pair(attr(&head, "data-centre-m")),
                centre_px: pair(attr(&head, "data-centre-px")),
                body: chunk[head_end + 1..body_end].trim().to_string(),
            }
        })
        .collect()
}

/// The axes of a panel.
fn axes(name: &str) -> (usize, usize) {
    match name {
        "x–z" => (0, 2),
        "y–z" => (1, 2),
        "x–y" => (0, 1),
        other => panic!("panel {other}"),
    }
}

/// A CSV row: target and tip (`None` where not reached).
type Row = ([f64; 3], Option<[f64; 3]>);

/// The CSV's rows.
fn csv_rows(path: &std::path::Path) -> Vec<Row> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().skip(1);
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| header.iter().position(|c| *c == n).unwrap();
    let (x, tx) = (col("x_m"), col("tip_x_m"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let v = |i: usize| f[i].parse::<f64>().ok();
            let target = [v(x).unwrap(), v(x + 1).unwrap(), v(x + 2).unwrap()];
            let tip = v(tx).map(|a| [a, v(tx + 1).unwrap(), v(tx + 2).unwrap()]);
            (target, tip)
        })
        .collect()
}

fn run_track(traj: &str, name: &str, extra: &[&str]) -> (String, Vec<Row>) {
    let csv = scratch(&format!("{name}-pressures.csv"));
    let svg = scratch(&format!("{name}.svg"));
    let mut args = vec![
        "track",
        traj,
        "--robot",
        &robot_path(),
        "-o",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]
    .into_iter()
    .map(String::from)
    .collect::<Vec<_>>();
    args.extend(extra.iter().map(|s| s.to_string()));
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    let o = ancf(&refs);
    assert!(o.status.success(), "{}", stderr(&o));
    (std::fs::read_to_string(&svg).unwrap(), csv_rows(&csv))
}

fn robot_path() -> String {
    robot()
}

#[test]
fn the_circle_drawn_maps_back_onto_the_csv_tips() {
    let (svg, rows) = run_track(
        &common::example("trajectories/spatial-circle.csv"),
        "svg-circle",
        &[],
    );
    assert_well_formed(&svg);
    let ps = panels(&svg);
    let names: Vec<&str> = ps.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(names, ["x–z", "y–z", "x–y"]);
    // One scale for all three.
    assert!(ps.iter().all(|p| p.scale == ps[0].scale));
    for p in &ps {
        let (h, v) = axes(&p.name);
        // The drawing's resolution: 0.01 px, rounded to 0.005 px.
        let tol = 0.0051 / p.scale + 1e-12;
        let reached = p.polylines("reached");
        assert_eq!(reached.len(), 1, "{}: one unbroken path", p.name);
        let drawn = &reached[0];
        assert!(drawn.len() >= 37, "{}: {} points", p.name, drawn.len());
        for (a, b) in drawn {
            let near = rows
                .iter()
                .filter_map(|r| r.1)
                .any(|t| (t[h] - a).abs() <= tol && (t[v] - b).abs() <= tol);
            assert!(near, "{}: drawn ({a}, {b}) m is no CSV tip", p.name);
        }
        // And every tip is drawn (37 points, none closer than the thinning step).
        for t in rows.iter().filter_map(|r| r.1) {
            assert!(
                drawn
                    .iter()
                    .any(|(a, b)| (t[h] - a).abs() <= tol && (t[v] - b).abs() <= tol),
                "{}: tip {t:?} not drawn",
                p.name
            );
        }
        let targets = p.polylines("targets");
        assert_eq!(targets.len(), 1);
        assert!(targets[0].iter().all(|(a, b)| rows
            .iter()
            .any(|r| (r.0[h] - a).abs() <= tol && (r.0[v] - b).abs() <= tol)));
        assert!(p.circles("unreachable").is_empty());
        let start = p.circles("start");
        assert_eq!(start.len(), 1);
        assert!(
            (start[0].0 - rows[0].0[h]).abs() <= tol && (start[0].1 - rows[0].0[v]).abs() <= tol
        );
    }
}

#[test]
fn unreachable_targets_are_ringed_and_break_the_path() {
    let traj = write_scratch(
        "svg-unreachable.csv",
        "x_m,y_m,z_m\n0.04,0,-0.29\n0.03,0.02,-0.29\n0.3,0,0\n0.0,0.04,-0.28\n0.01,0.03,-0.29\n",
    );
    let (svg, rows) = run_track(
        traj.to_str().unwrap(),
        "svg-unreachable",
        &["--allow-unreachable"],
    );
    assert_well_formed(&svg);
    assert!(rows[2].1.is_none(), "the far target is not reached");
    for p in panels(&svg) {
        let (h, v) = axes(&p.name);
        let tol = 0.0051 / p.scale + 1e-12;
        let rings = p.circles("unreachable");
        assert_eq!(rings.len(), 1, "{}", p.name);
        let far = rows[2].0;
        assert!((rings[0].0 - far[h]).abs() <= tol && (rings[0].1 - far[v]).abs() <= tol);
        assert_eq!(
            p.polylines("reached").len(),
            2,
            "{}: broken at the far point",
            p.name
        );
        assert!(p.circles("reached").is_empty());
    }
    // A reached point alone between unreachable ones is a dot, where its tip is.
    let traj = write_scratch(
        "svg-lonely.csv",
        "x_m,y_m,z_m
0.04,0,-0.29
0.3,0,0
0.0,0.04,-0.28
0.3,0.1,0
",
    );
    let (svg, rows) = run_track(
        traj.to_str().unwrap(),
        "svg-lonely",
        &["--allow-unreachable"],
    );
    assert_well_formed(&svg);
    for p in panels(&svg) {
        let (h, v) = axes(&p.name);
        let tol = 0.0051 / p.scale + 1e-12;
        assert!(p.polylines("reached").is_empty(), "{}", p.name);
        assert_eq!(p.circles("unreachable").len(), 2, "{}", p.name);
        let dots = p.circles("reached");
        assert_eq!(dots.len(), 2, "{}", p.name);
        for (dot, row) in dots.iter().zip([&rows[0], &rows[2]]) {
            let t = row.1.expect("reached");
            assert!((dot.0 - t[h]).abs() <= tol && (dot.1 - t[v]).abs() <= tol);
        }
    }
}

#[test]
fn a_long_trajectory_makes_a_bounded_drawing() {
    // 40 laps of 200 points (8000 points, 0.9 mm apart): the paths are thinned to at most
    // 5000 points each as they stream in.
    let mut text = String::from("x_m,y_m,z_m\n");
    for i in 0..8000 {
        let a = i as f64 / 200.0 * std::f64::consts::TAU;
        text.push_str(&format!("{},{},-0.29\n", 0.03 * a.cos(), 0.03 * a.sin()));
    }
    let traj = write_scratch("svg-long.csv", &text);
    // The first point, on a mirror plane of the chambers, starts on a branch that ends at
    // line 7 (a branch jump since the track reports them; tests/spatial_jump.rs).
    let (svg, rows) = run_track(
        traj.to_str().unwrap(),
        "svg-long",
        &["--allow-branch-jumps"],
    );
    assert_eq!(rows.len(), 8000);
    assert_well_formed(&svg);
    assert!(svg.len() < 600_000, "{} bytes", svg.len());
    for p in panels(&svg) {
        for path in p.polylines("reached").iter().chain(&p.polylines("targets")) {
            assert!(
                path.len() <= 5001 && path.len() > 1000,
                "{}: {}",
                p.name,
                path.len()
            );
        }
    }
}
