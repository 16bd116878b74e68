//! The solver against independent references (exact arcs, the exact elastica, small-deflection
//! formulas): with 8 elements per section and the default EA, every tip error is at most
//! 2e-3 of the length. The 4-element errors are printed (README table) and bounded loosely.

use ancf_suite::accuracy::run;

#[test]
fn eight_elements_within_two_per_mille_of_the_length() {
    for case in run(8, None) {
        println!("8 elements: {:<40} {:.2e}", case.name, case.error);
        assert!(
            case.error <= 2e-3,
            "{}: error {:.3e} > 2e-3",
            case.name,
            case.error
        );
        if case.name.contains("δ = 1e-3 L") {
            // Small deflection: linear theory holds to O((δ/L)²) = 1e-6.
            assert!(
                case.error <= 1e-5,
                "{}: relative error {:.3e}",
                case.name,
                case.error
            );
        }
    }
}

#[test]
fn four_elements_as_documented() {
    // README: with the paper's 4 elements the worst case (PL²/EI = 10) is 7.6e-3 of the length.
    for case in run(4, None) {
        println!("4 elements: {:<40} {:.2e}", case.name, case.error);
        assert!(
            case.error <= 1e-2,
            "{}: error {:.3e} > 1e-2",
            case.name,
            case.error
        );
    }
}

#[test]
fn refinement_converges_on_the_elastica() {
    // Independent of the EA rule's tuning: with EA tied to EI/l², refining 4 → 16 elements
    // must shrink the error on the hardest elastica case by at least 5×.
    let e = |n| {
        run(n, None)
            .into_iter()
            .find(|c| c.name.contains("= 10"))
            .map(|c| c.error)
            .expect("case present")
    };
    let (e4, e16) = (e(4), e(16));
    assert!(e16 * 5.0 < e4, "4 elements {e4:.3e}, 16 elements {e16:.3e}");
}
