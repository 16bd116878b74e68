//! Writes the shipped trajectories of `ancf track` into `examples/trajectories/`: the letters
//! "SJTU" of the paper's tracking experiment (§V-D, Fig. 12) and a circle.
//!
//! ```text
//! cargo run --release --example make_trajectories
//! ```
//!
//! Each letter is one continuous stroke, as the robot's tip traces it, sampled at 38 points
//! uniformly spaced along the stroke's length (the paper's m = 38), first and last point at
//! the stroke's ends. The letters stand side by side in the lower workspace of the paper's
//! robot hanging down, each on one solution branch for 0 g and 30 g: checked with
//! `ancf track` (and by `crates/ancf-cli/tests/track.rs`).

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

/// Points per trajectory (the paper's m).
const POINTS: usize = 38;
/// Letter height and width, m.
const HEIGHT: f64 = 0.035;
const WIDTH: f64 = 0.022;
/// Letter centres, m: side by side along x, each on the middle of the workspace's band at
/// its x (the band, reachable within 200 kPa at 0 g and 30 g, rises to the right:
/// y ∈ [−0.300, −0.250] m at x = 0.04 m, [−0.285, −0.225] m at x = 0.10 m).
const CENTRES: [(char, f64, f64); 4] = [
    ('S', 0.030, -0.2765),
    ('J', 0.055, -0.2720),
    ('T', 0.080, -0.2650),
    ('U', 0.105, -0.2525),
];
/// The circle: centre and radius, m.
const CIRCLE: (f64, f64, f64) = (0.08, -0.27, 0.02);

/// A dense polyline of the letter's stroke in a box of `w × h` centred at the origin.
fn stroke(letter: char, w: f64, h: f64) -> Vec<(f64, f64)> {
    let mut p = Vec::new();
    let arc = |p: &mut Vec<(f64, f64)>, c: (f64, f64), r: (f64, f64), a0: f64, a1: f64| {
        let n = 400;
        for i in 0..=n {
            let a = (a0 + (a1 - a0) * i as f64 / n as f64).to_radians();
            p.push((c.0 + r.0 * a.cos(), c.1 + r.1 * a.sin()));
        }
    };
    let line = |p: &mut Vec<(f64, f64)>, a: (f64, f64), b: (f64, f64)| {
        let n = 400;
        for i in 0..=n {
            let t = i as f64 / n as f64;
            p.push((a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t));
        }
    };
    match letter {
        // Two stacked half-ellipses: the upper one counter-clockwise from its upper right
        // round to the middle, the lower one clockwise from the middle round to its lower left.
        'S' => {
            let r = (w / 2.0, h / 4.0);
            arc(&mut p, (0.0, h / 4.0), r, 25.0, 270.0);
            arc(&mut p, (0.0, -h / 4.0), r, 90.0, -155.0);
        }
        // Down the stem on the right, then the hook round to the left and a little up.
        'J' => {
            let r = 0.4 * w;
            let stem_x = w / 2.0 - 0.1 * w;
            line(&mut p, (stem_x, h / 2.0), (stem_x, -h / 2.0 + r));
            arc(&mut p, (stem_x - r, -h / 2.0 + r), (r, r), 0.0, -200.0);
        }
        // The bar from left to right, back to the middle, down the stem.
        'T' => {
            line(&mut p, (-w / 2.0, h / 2.0), (w / 2.0, h / 2.0));
            line(&mut p, (w / 2.0, h / 2.0), (0.0, h / 2.0));
            line(&mut p, (0.0, h / 2.0), (0.0, -h / 2.0));
        }
        // Down the left side, round the bottom, up the right side.
        'U' => {
            let r = w / 2.0;
            line(&mut p, (-r, h / 2.0), (-r, -h / 2.0 + r));
            arc(&mut p, (0.0, -h / 2.0 + r), (r, r), 180.0, 360.0);
            line(&mut p, (r, -h / 2.0 + r), (r, h / 2.0));
        }
        _ => unreachable!("no stroke for {letter}"),
    }
    p
}

/// `n` points uniformly spaced along a polyline's length, both ends included.
fn resample(p: &[(f64, f64)], n: usize) -> Vec<(f64, f64)> {
    let mut s = vec![0.0];
    for w in p.windows(2) {
        let d = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        s.push(s.last().unwrap() + d);
    }
    let total = *s.last().unwrap();
    let mut out = Vec::with_capacity(n);
    let mut j = 0;
    for k in 0..n {
        let t = total * k as f64 / (n - 1) as f64;
        while j + 2 < s.len() && s[j + 1] < t {
            j += 1;
        }
        let seg = s[j + 1] - s[j];
        let f = if seg > 0.0 {
            ((t - s[j]) / seg).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push((
            p[j].0 + (p[j + 1].0 - p[j].0) * f,
            p[j].1 + (p[j + 1].1 - p[j].1) * f,
        ));
    }
    out
}

/// Smallest and largest value.
fn extent(values: impl Iterator<Item = f64>) -> (f64, f64) {
    values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    })
}

fn write(dir: &Path, name: &str, header: &str, points: &[(f64, f64)]) {
    let mut o = String::new();
    for line in header.lines() {
        let _ = writeln!(o, "# {line}");
    }
    o.push_str("x_m,y_m\n");
    for (x, y) in points {
        // 0.1 µm resolution, far below anything a robot resolves.
        let _ = writeln!(o, "{:.7},{:.7}", x + 0.0, y + 0.0);
    }
    let path = dir.join(name);
    std::fs::write(&path, o).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    println!("wrote {}", path.display());
}

const CHECKED: &str =
    "Checked with `ancf track` on the built-in robot (base -90°, hanging down) for payloads of\n\
0 g and 30 g (--payload-kg 0 and 0.03): one solution branch, no branch jumps, no unreachable\n\
points. Written by `cargo run --release --example make_trajectories`.";

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/trajectories");
    std::fs::create_dir_all(&dir).expect("create examples/trajectories");
    for (letter, cx, cy) in CENTRES {
        let pts: Vec<(f64, f64)> = resample(&stroke(letter, WIDTH, HEIGHT), POINTS)
            .into_iter()
            .map(|(x, y)| (cx + x, cy + y))
            .collect();
        let (x0, x1) = extent(pts.iter().map(|p| p.0));
        let (y0, y1) = extent(pts.iter().map(|p| p.1));
        let header = format!(
            "The letter \"{letter}\" of the paper's \"SJTU\" tracking experiment (§V-D, Fig. 12): one continuous\n\
             stroke, {POINTS} points uniformly spaced along it; x in [{x0:.4}, {x1:.4}] m, y in [{y0:.4}, {y1:.4}] m\n\
             ({:.1} cm wide, {:.1} cm tall).\n{CHECKED}",
            (x1 - x0) * 100.0,
            (y1 - y0) * 100.0
        );
        write(&dir, &format!("{letter}.csv"), &header, &pts);
    }
    let (cx, cy, r) = CIRCLE;
    // Closed: the last point is the first; counter-clockwise from the rightmost point.
    let pts: Vec<(f64, f64)> = (0..POINTS)
        .map(|k| {
            let a = 2.0 * PI * k as f64 / (POINTS - 1) as f64;
            (cx + r * a.cos(), cy + r * a.sin())
        })
        .collect();
    let header = format!(
        "A circle of radius {} cm centred at ({cx}, {cy}) m, {POINTS} points, closed (the last point is the\n\
         first), counter-clockwise from the rightmost point.\n{CHECKED}",
        r * 100.0
    );
    write(&dir, "circle.csv", &header, &pts);
}
