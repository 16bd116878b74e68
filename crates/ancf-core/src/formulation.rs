//! Which element energy a robot is solved with ([the model page](crate::model#the-accurate-formulation)).

/// The axial stiffness of the accurate formulation, unless a section gives `ea_n`:
/// `EA = ACCURATE_EA_FACTOR · EI / l²`, `l` the element length.
///
/// Why so much larger than [`crate::DEFAULT_EA_FACTOR`]: the accurate element integrates the
/// axial strain at the three Lobatto points only, which leaves a cubic element free to bend
/// inextensibly, so a stiff penalty no longer locks; what is left of the axial term is the
/// shortening `ε ≈ tension / EA`. Measured on the formulation study
/// (`examples/formulations.rs` in the repository): 1e3 leaves the elastica at 1.6e-4 L with 8 elements (the
/// shortening), 3e3 halves that, and with the torque-pair actuation 1e4 made the solver's
/// load path fail on a few robot cases (the axial valley too narrow for its continuation).
/// With the reference actuation 1e4 solves every study case, lowers the elastica and the
/// weight group at 8–16 elements (4.7e-5 and 2.3e-7 m at 8) but raises the robot group by
/// 3–11 % at 4–8 elements (7.7e-5, 4.8e-6 m), and 1.5e3 stalls the 8 → 16 order below 2.5:
/// 3000 is kept.
pub const ACCURATE_EA_FACTOR: f64 = 3000.0;

/// The element energy of a robot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Formulation {
    /// The paper's energy (the default): `½∫EA ε² + EI |r''|²` with Green strain `ε`, exact
    /// (5-point Gauss) integration, `EA = DEFAULT_EA_FACTOR · EI / l²`.
    #[default]
    Paper,
    /// Exact curvature `κ = (r' × r'') / |r'|²` (3-point Gauss) and the stretch `|r'|` at
    /// the 3 Lobatto points, `EA = ACCURATE_EA_FACTOR · EI / l²`, both measured from each
    /// element's reference: its cubic Hermite interpolant of the arc `κ0 = M / EI` of its
    /// section's torque (so a pure torque gives the exact arc at any element count).
    /// Validated in `f64` only (in `f32` the stiff axial term meets the float's rounding:
    /// many cold solves of the paper robot do not converge).
    Accurate,
}

impl Formulation {
    /// Every formulation, the default first.
    pub const ALL: [Formulation; 2] = [Formulation::Paper, Formulation::Accurate];

    /// The name a robot file uses (`formulation = "…"`).
    pub fn name(self) -> &'static str {
        match self {
            Formulation::Paper => "paper",
            Formulation::Accurate => "accurate",
        }
    }

    /// The formulation of a name, exactly as [`Formulation::name`] writes it.
    pub fn from_name(name: &str) -> Option<Formulation> {
        Formulation::ALL.into_iter().find(|f| f.name() == name)
    }

    /// The factor of the default axial stiffness `EA = factor · EI / l²`.
    pub fn ea_factor(self) -> f64 {
        match self {
            Formulation::Paper => crate::robot::DEFAULT_EA_FACTOR,
            Formulation::Accurate => ACCURATE_EA_FACTOR,
        }
    }
}
