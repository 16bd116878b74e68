//! The formulation study: worst tip errors per case group against the exact
//! Kirchhoff rod at 2, 4, 8, 16 elements per section, with the observed orders, for the paper
//! and the accurate formulation, and beside
//! them the peer, Exudyn 1.13.6's `ANCFCable2D` (see `ancf_suite::study`).
//!
//! ```text
//! cargo run --release -p ancf-suite --example formulations            # ours only
//! scripts/peer/exudyn.sh                                              # the peer, by hand
//! cargo run --release -p ancf-suite --example formulations -- --peer target/peer/exudyn.json
//! ```
//!
//! `--write-cases PATH` writes the cases as JSON (what `exudyn.sh` feeds Exudyn, so both
//! solve the same rods). Times are medians of wall time per static solve (ours: `Solver::solve`
//! from a built solver, `--repeats` runs per case; Exudyn: `SolveStatic` of an assembled
//! system), then the median over the group's cases; criterion numbers for our solver are in
//! the README's Performance section.

use std::collections::HashMap;
use std::time::Instant;

use ancf_core::Solver;
use ancf_suite::json::Json;
use ancf_suite::study::{
    accurate_formulation, order, paper_formulation, Group, GroupErrors, Outcome, Study,
    ELEMENT_COUNTS, NODES,
};
use ancf_suite::Point;

/// The peer's results: `(configuration, elements, case)` → tip (None: failed) and seconds.
type Peer = HashMap<(String, usize, String), (Option<Point>, f64)>;

fn arg(args: &[String], name: &str) -> Option<String> {
    let i = args.iter().position(|a| a == name)?;
    Some(
        args.get(i + 1)
            .unwrap_or_else(|| panic!("{name} takes a value"))
            .clone(),
    )
}

fn read_peer(path: &str) -> (String, Peer) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let doc = Json::parse(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let name = doc.get("peer").and_then(Json::as_str).unwrap_or("peer");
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
            let x = t.first()?.as_f64()?;
            Some((x, t.get(1)?.as_f64()?))
        });
        let seconds = r
            .get("median_solve_s")
            .and_then(Json::as_f64)
            .unwrap_or(f64::NAN);
        peer.insert((s("configuration"), elements, s("case")), (tip, seconds));
    }
    (name.to_string(), peer)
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

/// Median over the group's cases of the median time of `repeats` solves, s.
fn our_time_s(study: &Study, group: Group, elements: usize, repeats: usize, accurate: bool) -> f64 {
    let per_case = study.group(group).map(|k| {
        let mut robot = k.case.robot(elements);
        if accurate {
            robot = robot.with_formulation(ancf_core::Formulation::Accurate);
        }
        let load = k.case.load();
        let solver = Solver::<f64, NODES>::new(&robot).expect("fits");
        let times = (0..repeats)
            .map(|_| {
                let t = Instant::now();
                let s = solver.solve(&load);
                let dt = t.elapsed().as_secs_f64();
                std::hint::black_box(s).ok();
                dt
            })
            .collect();
        median(times)
    });
    median(per_case.collect())
}

fn peer_errors(study: &Study, peer: &Peer, config: &str, g: Group, n: usize) -> GroupErrors {
    study.group_errors(g, n, |case, _, _| {
        match peer.get(&(config.to_string(), n, case.name.clone())) {
            Some((Some(tip), _)) => Outcome::Tip(*tip),
            Some((None, _)) => Outcome::Failed("static solve failed".into()),
            None => Outcome::Failed("not in the peer's file".into()),
        }
    })
}

fn peer_time_s(study: &Study, peer: &Peer, config: &str, g: Group, n: usize) -> f64 {
    median(
        study
            .group(g)
            .filter_map(|k| peer.get(&(config.to_string(), n, k.case.name.clone())))
            .map(|(_, t)| *t)
            .collect(),
    )
}

fn fmt_order(prev: Option<&GroupErrors>, e: &GroupErrors) -> String {
    prev.map_or("".into(), |p| format!("{:.2}", order(p.worst_m, e.worst_m)))
}

fn print_group(study: &Study, g: Group, peer: Option<&(String, Peer)>, repeats: usize) {
    println!("### ({}) {}\n", g.letter(), g.title());
    let ours: Vec<GroupErrors> = ELEMENT_COUNTS
        .iter()
        .map(|&n| study.group_errors(g, n, |_, r, l| paper_formulation(r, l)))
        .collect();
    let accurate: Vec<GroupErrors> = ELEMENT_COUNTS
        .iter()
        .map(|&n| study.group_errors(g, n, |_, r, l| accurate_formulation(r, l)))
        .collect();
    match peer {
        None => {
            println!(
                "| el/section | ours (paper) | / L | order | ours (accurate) | / L | order \
                 | ours, time/solve | accurate, time/solve |"
            );
            println!("|---|---|---|---|---|---|---|---|---|");
        }
        Some((name, _)) => {
            println!(
                "| el/section | ours (paper) | / L | order | ours (accurate) | / L | order \
                 | {name} best | / L | order | best / ours | best / accurate \
                 | {name} default | order | ours, time/solve | accurate, time/solve \
                 | best, time/solve |"
            );
            println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
        }
    }
    let mut prev: [Option<GroupErrors>; 3] = [None, None, None];
    let mut prev_accurate: Option<GroupErrors> = None;
    for (i, &n) in ELEMENT_COUNTS.iter().enumerate() {
        let e = &ours[i];
        let a = &accurate[i];
        let t = our_time_s(study, g, n, repeats, false);
        let ta = our_time_s(study, g, n, repeats, true);
        let mut row = format!(
            "| {n} | {:.2e} m | {:.2e} | {} | {:.2e} m | {:.2e} | {} |",
            e.worst_m,
            e.worst_per_length,
            fmt_order(prev[0].as_ref(), e),
            a.worst_m,
            a.worst_per_length,
            fmt_order(prev_accurate.as_ref(), a),
        );
        if let Some((_, p)) = peer {
            let best = peer_errors(study, p, "best", g, n);
            let default = peer_errors(study, p, "default", g, n);
            row += &format!(
                " {:.2e} m | {:.2e} | {} | {:.2} | {:.2} | {:.2e} m | {} |",
                best.worst_m,
                best.worst_per_length,
                fmt_order(prev[1].as_ref(), &best),
                best.worst_m / e.worst_m,
                best.worst_m / a.worst_m,
                default.worst_m,
                fmt_order(prev[2].as_ref(), &default),
            );
            for (what, f) in [("best", &best), ("default", &default)] {
                if !f.failed.is_empty() {
                    eprintln!(
                        "({}) {n} el, peer {what}: failed {:?}",
                        g.letter(),
                        f.failed
                    );
                }
            }
            let tb = peer_time_s(study, p, "best", g, n);
            row += &format!(
                " {:.3} ms | {:.3} ms | {:.3} ms |",
                t * 1e3,
                ta * 1e3,
                tb * 1e3
            );
            prev[1] = Some(best);
            prev[2] = Some(default);
        } else {
            row += &format!(" {:.3} ms | {:.3} ms |", t * 1e3, ta * 1e3);
        }
        if !e.failed.is_empty() {
            eprintln!("({}) {n} el, ours: failed {:?}", g.letter(), e.failed);
        }
        if !a.failed.is_empty() {
            eprintln!("({}) {n} el, accurate: failed {:?}", g.letter(), a.failed);
        }
        println!("{row}");
        prev[0] = Some(e.clone());
        prev_accurate = Some(a.clone());
    }
    let worst: Vec<&str> = ours.iter().map(|e| e.worst_case.as_str()).collect();
    println!(
        "\n{} cases; ours worst at 2/4/8/16 el: {}\n",
        study.group(g).count(),
        worst.join(" / ")
    );
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let study = Study::new();
    if let Some(path) = arg(&args, "--write-cases") {
        let cases: Vec<String> = study.kept.iter().map(|k| k.case.to_json()).collect();
        let doc = format!("{{\"cases\": [\n{}\n]}}\n", cases.join(",\n"));
        if let Some(dir) = std::path::Path::new(&path).parent() {
            std::fs::create_dir_all(dir).expect("create the directory");
        }
        std::fs::write(&path, doc).unwrap_or_else(|e| panic!("{path}: {e}"));
        eprintln!("{} cases written to {path}", study.kept.len());
        return;
    }
    let repeats = arg(&args, "--repeats").map_or(5, |r| r.parse().expect("--repeats N"));
    let peer = arg(&args, "--peer").map(|p| read_peer(&p));
    println!(
        "Worst |tip − exact| per group (exact: `ancf_suite::kirchhoff`, ~1e-13 m); ours is the \
         paper formulation with the default EA = 700 EI/l² and the accurate one (exact curvature, \
         Lobatto axial strain, EA = 3000 EI/l², the actuation as each element's reference \
         arc); order = log₂(e_n / e_2n).\n"
    );
    for g in Group::ALL {
        print_group(&study, g, peer.as_ref(), repeats);
    }
    if study.skipped.is_empty() {
        println!("Skipped: none.");
    } else {
        println!("Skipped (in every column):");
        for (name, why) in &study.skipped {
            println!("- {name}: {why}");
        }
    }
}
