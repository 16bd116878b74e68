//! The accurate formulation on the four case groups of issue 11 (`ancf_suite::study`, exact
//! references by `ancf_suite::kirchhoff`): worst tip errors at 2, 4, 8, 16 elements per
//! section and the observed orders, against bounds measured here (errors +30 %, orders
//! −0.4), against Exudyn 1.13.6's best configuration at 4 and 8 elements on every group
//! (`scripts/peer/README.md`), and the paper formulation's errors, which this formulation
//! must leave as they were.
//!
//! Run with `cargo test --release --test accurate_formulation`.

use ancf_suite::study::{
    accurate_formulation, order, paper_formulation, Group, Study, ELEMENT_COUNTS,
};

/// Measured worst errors of the accurate formulation, m, at 2, 4, 8, 16 elements
/// (`examples/formulations.rs`). The arcs are exact to rounding: a pure section torque is
/// each element's reference configuration.
const MEASURED: [(Group, [f64; 4]); 4] = [
    (
        Group::EndMoment,
        [2.072e-15, 2.052e-15, 2.012e-15, 2.031e-15],
    ),
    (Group::TipLoad, [4.382e-3, 6.831e-4, 7.384e-5, 1.237e-5]),
    (Group::OwnWeight, [4.066e-5, 3.426e-6, 2.960e-7, 5.125e-8]),
    (Group::PaperRobot, [1.073e-3, 7.511e-5, 4.332e-6, 6.467e-7]),
];

/// The paper formulation's worst errors, m, at 2, 4, 8, 16 elements, as measured before the
/// accurate formulation's reference actuation (to the last digit printed by `{:?}`).
const PAPER: [(Group, [f64; 4]); 4] = [
    (
        Group::EndMoment,
        [
            0.025187684064701652,
            0.0011684766417121716,
            0.000109046744977977,
            5.058139974864357e-5,
        ],
    ),
    (
        Group::TipLoad,
        [
            0.04134501770137479,
            0.0076187247317686954,
            0.0009217550925849188,
            5.3638442786534174e-5,
        ],
    ),
    (
        Group::OwnWeight,
        [
            0.0008187058028429094,
            7.951569498161768e-5,
            5.361149214334083e-6,
            2.1857957889189083e-7,
        ],
    ),
    (
        Group::PaperRobot,
        [
            0.0060499282716194765,
            0.0005797998989767999,
            6.539688828968808e-5,
            2.5995116136488085e-5,
        ],
    ),
];

/// Exudyn 1.13.6 best (ANCFCable2D, Lobatto axial), measured here, at 4 and 8 elements, m.
const EXUDYN_BEST: [(Group, [f64; 2]); 4] = [
    (Group::EndMoment, [5.58e-4, 3.71e-5]),
    (Group::TipLoad, [2.16e-3, 1.61e-4]),
    (Group::OwnWeight, [8.66e-6, 8.10e-7]),
    (Group::PaperRobot, [1.92e-4, 1.10e-5]),
];

/// The issue's table of Exudyn's best, at 4 and 8 elements, m.
const ISSUE_EXUDYN: [(Group, [f64; 2]); 4] = [
    (Group::EndMoment, [5.6e-4, 3.7e-5]),
    (Group::TipLoad, [2.5e-3, 1.7e-4]),
    (Group::OwnWeight, [9.4e-6, 5.8e-7]),
    (Group::PaperRobot, [2.1e-4, 1.2e-5]),
];

#[test]
fn accurate_formulation_errors_and_orders() {
    let study = Study::new();
    for (((group, measured), (_, exudyn)), (_, issue)) in
        MEASURED.iter().zip(EXUDYN_BEST).zip(ISSUE_EXUDYN)
    {
        let errors: Vec<f64> = ELEMENT_COUNTS
            .iter()
            .map(|&n| {
                let e = study.group_errors(*group, n, |_, r, l| accurate_formulation(r, l));
                assert!(e.failed.is_empty(), "{group:?} {n} el: {:?}", e.failed);
                e.worst_m
            })
            .collect();
        if *group == Group::EndMoment {
            // Exact at every element count (the exact references are ~1e-13 m themselves).
            for (&n, &e) in ELEMENT_COUNTS.iter().zip(&errors) {
                assert!(e < 1e-12, "arcs, {n} el: {e:e} m");
            }
        } else {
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
            // No stall: the 8 → 16 order stays above 2.5 (the paper's drops to 1.1 on the
            // arcs and 1.3 on the robot).
            assert!(order(errors[2], errors[3]) > 2.5, "{group:?}: {errors:?}");
        }
        // Beats the peer at 4 and 8 elements on every group, as measured here and as the
        // issue states it.
        for (k, bound) in [exudyn, issue].iter().enumerate() {
            assert!(
                errors[1] < bound[0] && errors[2] < bound[1],
                "{group:?}: {errors:?} vs Exudyn {bound:?} ({})",
                ["measured here", "the issue's table"][k]
            );
        }
    }
}

/// The paper formulation (the default) gives exactly the errors it gave before: the
/// accurate formulation's reference actuation does not touch its code path.
#[test]
fn paper_formulation_is_unchanged() {
    let study = Study::new();
    for (group, recorded) in PAPER {
        for (&n, &r) in ELEMENT_COUNTS.iter().zip(&recorded) {
            let e = study.group_errors(group, n, |_, robot, l| paper_formulation(robot, l));
            assert!(e.failed.is_empty(), "{group:?} {n} el: {:?}", e.failed);
            assert_eq!(e.worst_m, r, "{group:?} {n} el");
        }
    }
}
