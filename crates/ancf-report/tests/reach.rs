//! The reach bound that rejects far targets without a solve is sound: no equilibrium of the
//! model puts the tip beyond it (forward solves over the pressure box, payloads up to the
//! heaviest the examples use, several base angles and a soft axial rigidity).

use ancf_core::Robot;
use ancf_report::forward::{Actuation, ForwardRequest};
use ancf_report::{Model, Names};

#[test]
fn no_tip_is_beyond_the_reach_bound() {
    let paper = Robot::paper();
    let soft: Vec<_> = paper
        .sections()
        .iter()
        .map(|s| s.with_ea_n(s.ea_resolved_n() * 0.05))
        .collect();
    let soft = Robot::new(&soft, paper.base(), paper.gravity_m_s2()).unwrap();
    let mut worst: f64 = 0.0;
    for robot in [paper, soft] {
        for angle in [-90.0_f64, 0.0, 90.0] {
            let model = Model::new(robot.with_base_angle_rad(angle.to_radians()).unwrap()).unwrap();
            for payload in [0.0, 0.06, 0.2] {
                let bound = model.reach_bound_m(payload);
                for i in 0..5 {
                    for j in 0..5 {
                        let p = [-200.0 + 100.0 * f64::from(i), -200.0 + 100.0 * f64::from(j)];
                        let req = ForwardRequest::new(Actuation::PressuresKpa(&p), Names::Keys)
                            .with_payload_kg(payload);
                        let Ok(f) = model.forward(&req) else { continue };
                        let t = f.solution.tip();
                        let d = t.x_m.hypot(t.y_m);
                        worst = worst.max(d / bound);
                        assert!(
                            d <= bound,
                            "tip {d} m beyond the bound {bound} m at {p:?}, {payload} kg, {angle}°"
                        );
                    }
                }
            }
        }
    }
    // The bound is not vacuous: tips come within 25 % of it.
    assert!(worst > 0.75, "{worst}");
}
