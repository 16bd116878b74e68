// The spatial arm of examples/robots/spatial-three-chamber.toml, generic over the float, so
// that build.rs (f64, the references) and src/main.rs (f32, on the Cortex-M4F) build it from
// the same numbers: the paper's two sections (0.1528 m; EI 0.0231 and 0.0184 N·m²;
// GJ = EI / 1.5; 0.5 kg/m), three chambers each at 0°, 120°, 240° (S = 1.23e-6 and
// 1.44e-6 m³), hanging down (base quaternion [0, 1, 0, 0]), gravity -9.81 m/s² along z.

use ancf_core::nalgebra::{convert, RealField, Vector3};
use ancf_core::{SpatialError, SpatialRobot, SpatialSection};

/// The spatial arm in `T` with this payload at the tip, kg.
pub fn spatial_arm<T: RealField + Copy>(payload_kg: f64) -> Result<SpatialRobot<T>, SpatialError> {
    let k = |x: f64| -> T { convert(x) };
    let sections = [(0.0231, 1.23e-6), (0.0184, 1.44e-6)].map(|(ei, s)| {
        SpatialSection::new(k(0.1528), k(ei), k(ei / 1.5))
            .with_density(k(0.5))
            .with_even_chambers(3, k(s))
    });
    SpatialRobot::new(&sections, [k(0.0), k(1.0), k(0.0), k(0.0)])
        .and_then(|r| r.with_gravity(Vector3::new(k(0.0), k(0.0), k(-9.81))))
        .and_then(|r| r.with_payload(k(payload_kg)))
}
