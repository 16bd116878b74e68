//! Unit tests of the private shooting pieces.

use super::algebra::{quat_from_axis_angle, quat_from_matrix, quat_to_matrix, Vec3};
use super::shoot::{Problem, Unknowns};
use super::{Options, Rod, Section};

/// The variational columns against central differences of the shooting residual, on a
/// loaded two-section rod with plates and a base plate.
#[test]
fn shooting_jacobian_matches_finite_differences() {
    let mk = |ei: f64, m: Vec3| {
        Section::new(0.15, ei, ei / 1.5)
            .with_density(0.6)
            .with_moment(m)
            .with_plate(0.011, 0.01)
    };
    let rod = Rod::new(
        vec![mk(0.023, [0.2, -0.1, 0.02]), mk(0.018, [-0.05, 0.25, 0.0])],
        quat_from_axis_angle([0.2, 1.0, -0.4], 1.1),
    )
    .with_base_offset(0.011)
    .with_gravity([0.0, 0.0, -9.81])
    .with_payload(0.05)
    .with_tip_wrench([0.1, -0.2, 0.05], [0.01, 0.0, -0.02]);
    let p = Problem::new(&rod, &Options::default()).unwrap();
    let z: Unknowns = [0.3, -0.1, 1.2, 0.05, -0.08, 0.02];
    let shot = p.shoot(&z, 1.0, None);
    let scales = [
        p.force_scale,
        p.force_scale,
        p.force_scale,
        p.moment_scale,
        p.moment_scale,
        p.moment_scale,
    ];
    let mut worst = 0.0f64;
    for c in 0..6 {
        let h = 1e-6 * scales[c];
        let mut zp = z;
        zp[c] += h;
        let fp = p.shoot(&zp, 1.0, None).residual;
        zp[c] -= 2.0 * h;
        let fm = p.shoot(&zp, 1.0, None).residual;
        for i in 0..6 {
            // The Jacobian is with respect to the scaled unknowns.
            let fd = (fp[i] - fm[i]) / (2.0 * h) * scales[c];
            worst = worst.max((fd - shot.jacobian[i][c]).abs());
        }
    }
    assert!(worst < 1e-7, "{worst}");
}

#[test]
fn quaternions_round_trip_through_matrices() {
    for (axis, angle) in [
        ([1.0, 0.0, 0.0], 0.3),
        ([0.3, -1.0, 2.0], 2.9),
        ([0.0, 0.0, 1.0], core::f64::consts::PI),
        ([1.0, 1.0, 0.0], 3.1),
    ] {
        let q = quat_from_axis_angle(axis, angle);
        let back = quat_from_matrix(&quat_to_matrix(&q));
        let sign = if back[0] * q[0] + back[1] * q[1] + back[2] * q[2] + back[3] * q[3] < 0.0 {
            -1.0
        } else {
            1.0
        };
        for i in 0..4 {
            assert!((sign * back[i] - q[i]).abs() < 1e-14, "{q:?} {back:?}");
        }
    }
}
