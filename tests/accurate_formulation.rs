//! The accurate formulation on the four case groups of issue 11 (`ancf_suite::study`, exact
//! references by `ancf_suite::kirchhoff`): worst tip errors at 2, 4, 8, 16 elements per
//! section and the observed orders, against bounds measured here (errors +30 %, orders
//! −0.4), and against Exudyn 1.13.6's best configuration where it wins (`scripts/peer/README.md`).
//!
//! Run with `cargo test --release --test accurate_formulation`.

use ancf_suite::study::{accurate_formulation, order, Group, Study, ELEMENT_COUNTS};

/// Measured worst errors, m, at 2, 4, 8, 16 elements (`examples/formulations.rs`).
const MEASURED: [(Group, [f64; 4]); 4] = [
    (Group::EndMoment, [2.181e-2, 1.805e-3, 1.115e-4, 6.894e-6]),
    (Group::TipLoad, [4.382e-3, 6.831e-4, 7.384e-5, 1.237e-5]),
    (Group::OwnWeight, [4.066e-5, 3.426e-6, 2.960e-7, 5.125e-8]),
    (Group::PaperRobot, [2.663e-3, 1.724e-4, 1.023e-5, 7.463e-7]),
];

/// Exudyn 1.13.6 best (ANCFCable2D, Lobatto axial), measured here, at 4 and 8 elements, m.
const EXUDYN_BEST: [(Group, [f64; 2]); 4] = [
    (Group::EndMoment, [5.58e-4, 3.71e-5]),
    (Group::TipLoad, [2.16e-3, 1.61e-4]),
    (Group::OwnWeight, [8.66e-6, 8.10e-7]),
    (Group::PaperRobot, [1.92e-4, 1.10e-5]),
];

#[test]
fn accurate_formulation_errors_and_orders() {
    let study = Study::new();
    for ((group, measured), (_, exudyn)) in MEASURED.iter().zip(EXUDYN_BEST) {
        let errors: Vec<f64> = ELEMENT_COUNTS
            .iter()
            .map(|&n| {
                let e = study.group_errors(*group, n, |_, r, l| accurate_formulation(r, l));
                assert!(e.failed.is_empty(), "{group:?} {n} el: {:?}", e.failed);
                e.worst_m
            })
            .collect();
        for (i, (&e, &m)) in errors.iter().zip(measured).enumerate() {
            let n = ELEMENT_COUNTS[i];
            assert!(
                e <= 1.3 * m,
                "{group:?} {n} el: {e:e} m > bound {:e}",
                1.3 * m
            );
            if i > 0 {
                let observed = order(errors[i - 1], e);
                let expected = order(measured[i - 1], m);
                assert!(
                    observed >= expected - 0.4,
                    "{group:?} {} → {n} el: order {observed:.2}, measured {expected:.2}",
                    ELEMENT_COUNTS[i - 1]
                );
            }
        }
        // No stall: the 8 → 16 order stays above 2.5 on every group (the paper's drops to
        // 1.1 on the arcs and 1.3 on the robot).
        assert!(order(errors[2], errors[3]) > 2.5, "{group:?}: {errors:?}");
        // Beats the peer at 4 and 8 elements except on the arcs (documented).
        if *group != Group::EndMoment {
            assert!(
                errors[1] < exudyn[0] && errors[2] < exudyn[1],
                "{group:?}: {errors:?} vs Exudyn {exudyn:?}"
            );
        }
    }
}
