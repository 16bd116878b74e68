//! The spatial peer check of issue 14 (part 6): the spatial reference cases with their exact
//! answers (`ancf_suite::spatial`, shooting to ~1e-13 m) and, beside them, Exudyn 1.13.6.
//!
//! ```text
//! cargo run --release -p ancf-suite --example spatial_peer -- --write-cases target/peer/spatial-cases.json
//! scripts/peer/exudyn-spatial.sh          # the peer, by hand (writes target/peer/exudyn-spatial.json)
//! cargo run --release -p ancf-suite --example spatial_peer -- --peer target/peer/exudyn-spatial.json
//! cargo run --release -p ancf-suite --example spatial_peer -- --ours   # our solver only
//! ```
//!
//! The table gives, per case group, configuration and element count per section, the worst
//! `|tip − exact|` over the group's cases (absolute and per rod length), the case where it
//! occurs, and the median over the cases of the peer's median wall time per static solve.
//! Cases whose exact equilibrium is unstable (Jacobi's test of the reference) are listed but
//! left out of the worst error: a static solver may rightly leave them for another branch.
//! "coordinates" counts Exudyn's nodal coordinates, 7 per `NodeRigidBodyEP` node (position
//! and four Euler parameters), the clamped node included.
//! The first row of a group is the core's spatial solver (`ancf_core::SpatialSolver`, always
//! 4 Legendre modes × 3 strain components per section, so "unknowns" is 12 per section; see
//! `ours.rs` for how a case maps onto it and which cases cannot): its worst tip error, and
//! the median over the cases of its median cold solve and, where a previous case on the same
//! robot exists (group d: same mounting and payload, the previous pressure set), of the solve
//! warm-started from that equilibrium. Cases it cannot express are listed as not applicable.
//! The last line of a group is the exact reference's own time per solve (shooting, not a
//! finite-element model) for scale.

mod cases;
mod ours;

use std::collections::HashMap;
use std::time::Instant;

use ancf_suite::json::Json;
use cases::{Case, GROUPS};

/// The peer's results: `(configuration, elements, case)` → tip (None: failed) and seconds.
type Peer = HashMap<(String, usize, String), (Option<[f64; 3]>, f64)>;

/// The peer's file: its name, its configurations (name, description) and its results.
struct PeerFile {
    name: String,
    configs: Vec<(String, String)>,
    results: Peer,
}

/// Element counts per section of the table.
const ELEMENTS: [usize; 3] = [2, 4, 8];

fn arg(args: &[String], name: &str) -> Option<String> {
    let i = args.iter().position(|a| a == name)?;
    Some(
        args.get(i + 1)
            .unwrap_or_else(|| panic!("{name} takes a value"))
            .clone(),
    )
}

/// Reads the peer's file.
fn read_peer(path: &str) -> PeerFile {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let doc = Json::parse(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let name = doc.get("peer").and_then(Json::as_str).unwrap_or("peer");
    let mut configs = Vec::new();
    for c in doc
        .get("configurations")
        .and_then(Json::as_array)
        .unwrap_or(&[])
    {
        let s = |k: &str| {
            c.get(k)
                .and_then(Json::as_str)
                .unwrap_or_default()
                .to_string()
        };
        configs.push((s("name"), s("description")));
    }
    let mut peer = Peer::new();
    for r in doc.get("results").and_then(Json::as_array).unwrap_or(&[]) {
        let s = |k: &str| {
            r.get(k)
                .and_then(Json::as_str)
                .unwrap_or_default()
                .to_string()
        };
        let elements = r.get("elements").and_then(Json::as_f64).unwrap_or(0.0) as usize;
        let tip = r.get("tip_m").and_then(Json::as_array).and_then(|t| {
            Some([
                t.first()?.as_f64()?,
                t.get(1)?.as_f64()?,
                t.get(2)?.as_f64()?,
            ])
        });
        let seconds = r
            .get("median_solve_s")
            .and_then(Json::as_f64)
            .unwrap_or(f64::NAN);
        peer.insert((s("configuration"), elements, s("case")), (tip, seconds));
    }
    PeerFile {
        name: name.to_string(),
        configs,
        results: peer,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn distance(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Median time of one exact-reference solve, s.
fn reference_time_s(case: &Case, repeats: usize) -> f64 {
    median(
        (0..repeats)
            .map(|_| {
                let t = Instant::now();
                let s = case.rod.solve();
                let dt = t.elapsed().as_secs_f64();
                std::hint::black_box(s).ok();
                dt
            })
            .collect(),
    )
}

/// Our solver over a group: the table row, the notes (not applicable, failed, unstable).
fn ours_row(group: &[&Case], repeats: usize) -> (Option<String>, Vec<String>) {
    let mut worst = (0.0f64, 0.0f64, String::from("-"));
    let (mut cold, mut warm, mut notes, mut na) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let mut dof = 0;
    // The previous case on the same robot (group d: same mounting and payload), for warm.
    let mut prev: Option<(String, Vec<f64>)> = None;
    for c in group {
        let m = match ours::map(c) {
            Ok(m) => m,
            Err(why) => {
                na.push(format!("{}: {why}", c.name));
                prev = None;
                continue;
            }
        };
        let key = c.name.split(" kPa").next().unwrap_or_default();
        let key = key.rsplit_once(", [").map_or(key, |k| k.0).to_string();
        let warm_from = prev
            .as_ref()
            .filter(|(k, _)| c.pressures_kpa.is_some() && *k == key)
            .map(|(_, p)| p.as_slice());
        match ours::run(&m, warm_from, repeats) {
            Ok(o) => {
                dof = o.dof;
                cold.push(o.cold_s);
                warm.extend(o.warm_s);
                if let Some(w) = o.warm_tip_m {
                    let d = distance(w, o.tip_m);
                    if d.is_nan() || d >= 1e-9 {
                        notes.push(format!(
                            "ancf-core warm on {}: another equilibrium, {d:.2e} m from the cold one",
                            c.name
                        ));
                    }
                }
                let e = distance(o.tip_m, c.exact.tip.position_m);
                if c.exact.stable {
                    if e > worst.0 || !e.is_finite() {
                        worst = (e, e / c.rod.length_m(), c.name.clone());
                    }
                } else {
                    notes.push(format!(
                        "ancf-core on the unstable {}: tip {:.2e} m from the exact (unstable) \
                         equilibrium, reported {}",
                        c.name,
                        e,
                        if o.stable { "stable" } else { "unstable" }
                    ));
                }
            }
            Err(e) => notes.push(format!("ancf-core failed on {}: {e}", c.name)),
        }
        prev = Some((key, m.pressures_kpa));
    }
    if !na.is_empty() {
        notes.insert(
            0,
            format!(
                "ancf-core, not applicable ({} of {}): {}",
                na.len(),
                group.len(),
                na.join("; ")
            ),
        );
    }
    if cold.is_empty() {
        return (None, notes);
    }
    let warm = if warm.is_empty() {
        "-".to_string()
    } else {
        format!("{:.1} µs", median(warm) * 1e6)
    };
    let row = format!(
        "| ancf-core (Legendre strain) | 4 modes | {dof} | {:.2e} m | {:.2e} |  | {} | {:.1} µs | {warm} |",
        worst.0,
        worst.1,
        worst.2,
        median(cold) * 1e6
    );
    (Some(row), notes)
}

fn print_group(
    cases: &[Case],
    letter: &str,
    title: &str,
    peer: Option<&PeerFile>,
    ours: bool,
    repeats: usize,
) {
    let group: Vec<&Case> = cases.iter().filter(|c| c.group == letter).collect();
    println!("### ({letter}) {title}\n");
    let unstable: Vec<&str> = group
        .iter()
        .filter(|c| !c.exact.stable)
        .map(|c| c.name.as_str())
        .collect();
    let t_ref = median(group.iter().map(|c| reference_time_s(c, repeats)).collect());
    if peer.is_none() && !ours {
        println!(
            "{} cases, {} unstable; exact reference {:.3} ms/solve (no peer file given)\n",
            group.len(),
            unstable.len(),
            t_ref * 1e3
        );
        return;
    }
    println!(
        "| model | el/section | unknowns | worst tip error | / L | order | worst case \
         | time/solve (cold) | warm |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let sections = group.first().map_or(1, |c| c.rod.sections.len());
    let mut notes = Vec::new();
    if ours {
        let (row, n) = ours_row(&group, repeats.max(1) * 4 + 1);
        if let Some(row) = row {
            println!("{row}");
        }
        notes.extend(n);
    }
    for (config, _) in peer.map_or(&[][..], |p| &p.configs[..]) {
        let (name, p) = match peer {
            Some(f) => (&f.name, &f.results),
            None => break,
        };
        let mut prev: Option<f64> = None;
        for n in ELEMENTS {
            let mut worst = (0.0f64, 0.0f64, String::from("-"));
            let mut failed = Vec::new();
            let mut times = Vec::new();
            for c in &group {
                match p.get(&(config.clone(), n, c.name.clone())) {
                    Some((tip, t)) => {
                        times.push(*t);
                        match tip {
                            Some(tip) if c.exact.stable => {
                                let e = distance(*tip, c.exact.tip.position_m);
                                if e > worst.0 || !e.is_finite() {
                                    worst = (e, e / c.rod.length_m(), c.name.clone());
                                }
                            }
                            Some(_) => {}
                            None => failed.push(c.name.clone()),
                        }
                    }
                    None => failed.push(format!("{} (not in the peer's file)", c.name)),
                }
            }
            if times.is_empty() {
                continue;
            }
            let order = prev.map_or(String::new(), |e| format!("{:.2}", (e / worst.0).log2()));
            println!(
                "| {name} {config} | {n} | {} | {:.2e} m | {:.2e} | {order} | {} | {:.3} ms | - |",
                7 * (sections * n + 1),
                worst.0,
                worst.1,
                worst.2,
                median(times) * 1e3
            );
            if !failed.is_empty() {
                notes.push(format!(
                    "{name} {config}, {n} el/section: failed {}",
                    failed.join("; ")
                ));
            }
            prev = Some(worst.0);
        }
    }
    if !notes.is_empty() {
        println!();
        for n in notes {
            println!("- {n}");
        }
    }
    println!(
        "\n{} cases (unstable, left out of the worst error: {}); exact reference \
         {:.3} ms/solve\n",
        group.len(),
        if unstable.is_empty() {
            "none".to_string()
        } else {
            unstable.join("; ")
        },
        t_ref * 1e3
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cases = cases::all();
    if let Some(path) = arg(&args, "--write-cases") {
        if let Some(dir) = std::path::Path::new(&path).parent() {
            std::fs::create_dir_all(dir).expect("create the directory");
        }
        std::fs::write(&path, cases::to_json(&cases)).unwrap_or_else(|e| panic!("{path}: {e}"));
        eprintln!("{} cases written to {path}", cases.len());
        return;
    }
    let repeats = arg(&args, "--repeats").map_or(5, |r| r.parse().expect("--repeats N"));
    let peer = arg(&args, "--peer").map(|p| read_peer(&p));
    if let Some(p) = &peer {
        println!("Peer: {}", p.name);
        for (c, d) in &p.configs {
            println!("- {c}: {d}");
        }
        println!();
    }
    let ours = args.iter().any(|a| a == "--ours") || peer.is_some();
    for (letter, title) in GROUPS {
        print_group(&cases, letter, title, peer.as_ref(), ours, repeats);
    }
}
