//! Prints the accuracy table of the README: tip errors of the ANCF solver against exact
//! circular arcs, the exact tip-loaded elastica and the small-deflection formulas, with 4
//! and 8 elements.
//!
//! `cargo run --release --example accuracy [-- --ea-factor F]`; `--ea-factor` replaces the
//! default rule `EA = F · EI / l²` (to study the trade-off behind the default).

use ancf_core::DEFAULT_EA_FACTOR;
use ancf_suite::accuracy::run;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let factor = args
        .iter()
        .position(|a| a == "--ea-factor")
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse::<f64>().expect("--ea-factor takes a number"));
    println!(
        "EA = {} · EI / l². Large deflection: |tip − reference| / L; small deflection: relative error.\n",
        factor.unwrap_or(DEFAULT_EA_FACTOR)
    );
    println!("| case | 4 elements | 8 elements |");
    println!("|---|---|---|");
    let (four, eight) = (run(4, factor), run(8, factor));
    for (a, b) in four.iter().zip(&eight) {
        println!("| {} | {:.2e} | {:.2e} |", a.name, a.error, b.error);
    }
    let worst = eight.iter().map(|c| c.error).fold(0.0, f64::max);
    println!("\nworst with 8 elements: {worst:.2e}");
}
