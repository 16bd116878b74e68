//! The spatial peer check of issue 14 (part 6): the spatial reference cases with their exact
//! answers (`ancf_suite::spatial`, shooting to ~1e-13 m) and, beside them, Exudyn 1.13.6.
//!
//! ```text
//! cargo run --release -p ancf-suite --example spatial_peer -- --write-cases target/peer/spatial-cases.json
//! scripts/peer/exudyn-spatial.sh          # the peer, by hand (writes target/peer/exudyn-spatial.json)
//! cargo run --release -p ancf-suite --example spatial_peer -- --peer target/peer/exudyn-spatial.json
//! ```
//!
//! The table gives, per case group, configuration and element count per section, the worst
//! `|tip − exact|` over the group's cases (absolute and per rod length), the case where it
//! occurs, and the median over the cases of the peer's median wall time per static solve.
//! Cases whose exact equilibrium is unstable (Jacobi's test of the reference) are listed but
//! left out of the worst error: a static solver may rightly leave them for another branch.
//! "coordinates" counts Exudyn's nodal coordinates, 7 per `NodeRigidBodyEP` node (position
//! and four Euler parameters), the clamped node included.
//! The last line of a group is the exact reference's own time per solve (shooting, not a
//! finite-element model) for scale; the core's spatial solver is not part of this table yet.

mod cases;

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

fn print_group(cases: &[Case], letter: &str, title: &str, peer: Option<&PeerFile>, repeats: usize) {
    let group: Vec<&Case> = cases.iter().filter(|c| c.group == letter).collect();
    println!("### ({letter}) {title}\n");
    let unstable: Vec<&str> = group
        .iter()
        .filter(|c| !c.exact.stable)
        .map(|c| c.name.as_str())
        .collect();
    let t_ref = median(group.iter().map(|c| reference_time_s(c, repeats)).collect());
    let Some(PeerFile {
        name,
        configs,
        results: p,
    }) = peer
    else {
        println!(
            "{} cases, {} unstable; exact reference {:.3} ms/solve (no peer file given)\n",
            group.len(),
            unstable.len(),
            t_ref * 1e3
        );
        return;
    };
    println!(
        "| el/section | {name} configuration | coordinates | worst tip error | / L | order \
         | worst case | time/solve |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let sections = group.first().map_or(1, |c| c.rod.sections.len());
    let mut notes = Vec::new();
    for (config, _) in configs {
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
                "| {n} | {config} | {} | {:.2e} m | {:.2e} | {order} | {} | {:.3} ms |",
                7 * (sections * n + 1),
                worst.0,
                worst.1,
                worst.2,
                median(times) * 1e3
            );
            if !failed.is_empty() {
                notes.push(format!(
                    "{config}, {n} el/section: failed {}",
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
    for (letter, title) in GROUPS {
        print_group(&cases, letter, title, peer.as_ref(), repeats);
    }
}
