//! The formulation study: four case groups, each solved exactly by
//! [`crate::kirchhoff`], and the worst tip error of a formulation per group and element
//! count, with the observed convergence order. `examples/formulations.rs` prints the tables
//! (ours beside the peer, Exudyn's `ANCFCable2D`, measured by `scripts/peer/exudyn.sh`).
//!
//! A formulation is a function from a robot and a load to a tip ([`Outcome`]); the paper
//! formulation is [`paper_formulation`], and a second one adds a column by passing its own
//! function to [`Study::group_errors`].
//!
//! The groups, exactly as the table defines them:
//!
//! - [`Group::EndMoment`]: one section, L = 0.175 m, EI = 0.02 N·m², weightless, end moment
//!   `M = EI θ / L` bending it into arcs of θ = 90°, 180°, 270°;
//! - [`Group::TipLoad`]: one horizontal section, L = 1 m, EI = 1 N·m², weightless, downward
//!   tip load `PL²/EI` = 0.5, 1, 2, 5, 10 (the elastica);
//! - [`Group::OwnWeight`]: one horizontal paper section (L = 0.1528 m, EI = 0.0231 N·m²)
//!   under its own weight, 0.3, 0.5, 1 kg/m, with 0 or 30 g at the tip;
//! - [`Group::PaperRobot`]: [`Robot::paper`]'s two sections at 0.6 kg/m, hanging (−90°) and
//!   horizontal (0°), payload 0/30/60 g, all 9 combinations of {−200, 0, 200} kPa per
//!   section (the corners and edge midpoints of the ±200 kPa square), torques from the
//!   paper's chamber coefficients.
//!
//! Cases whose exact equilibrium is unstable (the load path loses stability) or where the
//! paper formulation snaps through at any element count are skipped in every column, so all
//! columns and element counts are measured on the same set ([`Study::skipped`]).

use ancf_core::{Base, Load, Robot, Section as AncfSection, Solver};

use crate::kirchhoff::{self, KirchhoffError, Rod, STANDARD_GRAVITY_M_S2};
use crate::Point;

/// Element counts per section of the study.
pub const ELEMENT_COUNTS: [usize; 4] = [2, 4, 8, 16];

/// Node capacity of the solver used for our formulations (2 sections × 16 elements fit).
pub const NODES: usize = 65;

/// The four case groups of the formulation study.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Group {
    /// (a) Pure end moment: circular arcs.
    EndMoment,
    /// (b) Tip-loaded weightless cantilever: the elastica.
    TipLoad,
    /// (c) A horizontal paper section under its own weight and a tip mass.
    OwnWeight,
    /// (d) The two-section paper robot, hanging and horizontal, with payload and pressures.
    PaperRobot,
}

impl Group {
    /// All groups in the order.
    pub const ALL: [Group; 4] = [
        Group::EndMoment,
        Group::TipLoad,
        Group::OwnWeight,
        Group::PaperRobot,
    ];

    /// The letter.
    pub fn letter(self) -> char {
        match self {
            Group::EndMoment => 'a',
            Group::TipLoad => 'b',
            Group::OwnWeight => 'c',
            Group::PaperRobot => 'd',
        }
    }

    /// A one-line description.
    pub fn title(self) -> &'static str {
        match self {
            Group::EndMoment => "one section (L = 0.175 m, EI = 0.02 N·m²), pure end moment, arcs of 90°, 180°, 270°",
            Group::TipLoad => "one horizontal section (L = 1 m, EI = 1 N·m²), tip load PL²/EI = 0.5, 1, 2, 5, 10",
            Group::OwnWeight => "one horizontal paper section (L = 0.1528 m, EI = 0.0231 N·m²), own weight 0.3/0.5/1 kg/m, 0 or 30 g at the tip",
            Group::PaperRobot => "two-section paper robot, 0.6 kg/m, hanging and horizontal, 0/30/60 g, {−200, 0, 200}² kPa",
        }
    }
}

/// One physical case: everything but the discretisation.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Its group.
    pub group: Group,
    /// A unique name (also the key of the peer's results).
    pub name: String,
    /// Sections from the base out (no plates; the torque is the section's torque pair).
    pub sections: Vec<kirchhoff::Section>,
    /// Chamber coefficients per section, m³ (only for building [`Robot`]s: the torques are
    /// given directly).
    pub chambers_m3: Vec<[f64; 2]>,
    /// Direction at the clamp, rad (−π/2 hangs down).
    pub base_angle_rad: f64,
    /// Gravity along −y, m/s².
    pub gravity_m_s2: f64,
    /// Mass at the tip, kg.
    pub payload_kg: f64,
    /// Extra vertical tip force, N (negative: down); only on weightless cases.
    pub tip_force_y_n: f64,
}

impl Case {
    /// Total flexible length, m (the `L` errors are divided by).
    pub fn length_m(&self) -> f64 {
        self.sections.iter().map(|s| s.length_m).sum()
    }

    /// The exact model: a dead tip force on a weightless rod is a payload under standard
    /// gravity (no other mass feels that gravity).
    pub fn rod(&self) -> Rod {
        let rod = Rod::new(self.sections.clone(), self.base_angle_rad);
        if self.tip_force_y_n != 0.0 {
            assert!(self.gravity_m_s2 == 0.0 && self.payload_kg == 0.0);
            rod.with_gravity(STANDARD_GRAVITY_M_S2)
                .with_payload(-self.tip_force_y_n / STANDARD_GRAVITY_M_S2)
        } else {
            rod.with_gravity(self.gravity_m_s2)
                .with_payload(self.payload_kg)
        }
    }

    /// Our robot with `elements` elements per section (default `EA`).
    pub fn robot(&self, elements: usize) -> Robot<f64> {
        let sections: Vec<AncfSection<f64>> = self
            .sections
            .iter()
            .zip(&self.chambers_m3)
            .map(|(s, c)| {
                AncfSection::new(
                    s.length_m,
                    elements,
                    s.ei_n_m2,
                    s.linear_density_kg_m,
                    *c,
                    200e3,
                )
            })
            .collect();
        let base = Base {
            angle_rad: self.base_angle_rad,
            offset_m: 0.0,
        };
        Robot::new(&sections, base, self.gravity_m_s2).expect("study robots are valid")
    }

    /// Our load: the section torques, payload and tip force.
    pub fn load(&self) -> Load<f64> {
        let torques: Vec<f64> = self.sections.iter().map(|s| s.torque_n_m).collect();
        Load::from_torques(&torques)
            .expect("at most 8 sections")
            .with_payload_kg(self.payload_kg)
            .with_tip_force_n(0.0, self.tip_force_y_n)
    }

    /// The case as a JSON object (for the peer script).
    pub fn to_json(&self) -> String {
        let sections: Vec<String> = self
            .sections
            .iter()
            .map(|s| {
                format!(
                    "{{\"length_m\": {:e}, \"ei_n_m2\": {:e}, \"linear_density_kg_m\": {:e}, \
                     \"torque_n_m\": {:e}}}",
                    s.length_m, s.ei_n_m2, s.linear_density_kg_m, s.torque_n_m
                )
            })
            .collect();
        format!(
            "{{\"group\": \"{}\", \"name\": \"{}\", \"sections\": [{}], \"base_angle_rad\": {:e}, \
             \"gravity_m_s2\": {:e}, \"payload_kg\": {:e}, \"tip_force_n\": [0.0, {:e}]}}",
            self.group.letter(),
            self.name,
            sections.join(", "),
            self.base_angle_rad,
            self.gravity_m_s2,
            self.payload_kg,
            self.tip_force_y_n
        )
    }
}

/// The paper's chamber coefficients (only used to build valid robots for single sections).
const UNUSED_CHAMBERS_M3: [f64; 2] = [1.23e-6, -1.36e-6];

fn one_section(group: Group, name: String, section: kirchhoff::Section) -> Case {
    Case {
        group,
        name,
        sections: vec![section],
        chambers_m3: vec![UNUSED_CHAMBERS_M3],
        base_angle_rad: 0.0,
        gravity_m_s2: 0.0,
        payload_kg: 0.0,
        tip_force_y_n: 0.0,
    }
}

/// Every case of a group, before any is skipped.
pub fn cases(group: Group) -> Vec<Case> {
    match group {
        Group::EndMoment => {
            let (l, ei) = (0.175, 0.02);
            [90.0f64, 180.0, 270.0]
                .iter()
                .map(|deg| {
                    let m = ei * deg.to_radians() / l;
                    let s = kirchhoff::Section::new(l, ei).with_torque(m);
                    one_section(group, format!("arc {deg}°"), s)
                })
                .collect()
        }
        Group::TipLoad => [0.5, 1.0, 2.0, 5.0, 10.0]
            .iter()
            .map(|k| Case {
                tip_force_y_n: -k,
                ..one_section(
                    group,
                    format!("PL²/EI = {k}"),
                    kirchhoff::Section::new(1.0, 1.0),
                )
            })
            .collect(),
        Group::OwnWeight => {
            let mut out = Vec::new();
            for rho in [0.3, 0.5, 1.0] {
                for grams in [0.0, 30.0] {
                    let s = kirchhoff::Section::new(0.1528, 0.0231).with_density(rho);
                    out.push(Case {
                        gravity_m_s2: STANDARD_GRAVITY_M_S2,
                        payload_kg: grams * 1e-3,
                        ..one_section(group, format!("{rho} kg/m, {grams} g"), s)
                    });
                }
            }
            out
        }
        Group::PaperRobot => paper_robot_cases(),
    }
}

fn paper_robot_cases() -> Vec<Case> {
    let paper = Robot::<f64>::paper();
    let mut out = Vec::new();
    for (base_deg, pose) in [(-90.0f64, "hanging"), (0.0, "horizontal")] {
        for grams in [0.0, 30.0, 60.0] {
            for p1 in [-200.0, 0.0, 200.0] {
                for p2 in [-200.0, 0.0, 200.0] {
                    let load = paper
                        .load_from_pressures_pa(&[p1 * 1e3, p2 * 1e3])
                        .expect("within the paper's limits");
                    let sections = paper
                        .sections()
                        .iter()
                        .zip(load.torques_n_m())
                        .map(|(s, m)| {
                            kirchhoff::Section::new(s.length_m, s.ei_n_m2)
                                .with_density(0.6)
                                .with_torque(*m)
                        })
                        .collect();
                    let chambers_m3 = paper
                        .sections()
                        .iter()
                        .map(|s| s.chamber_coefficients_m3)
                        .collect();
                    out.push(Case {
                        group: Group::PaperRobot,
                        name: format!("{pose}, {grams} g, ({p1}, {p2}) kPa"),
                        sections,
                        chambers_m3,
                        base_angle_rad: base_deg.to_radians(),
                        gravity_m_s2: STANDARD_GRAVITY_M_S2,
                        payload_kg: grams * 1e-3,
                        tip_force_y_n: 0.0,
                    });
                }
            }
        }
    }
    out
}

/// What a formulation returns for one case.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// The tip position, m.
    Tip(Point),
    /// The solver reached the load by snapping through to another branch.
    Snapped,
    /// No answer, and why.
    Failed(String),
}

/// The paper formulation (today's model): a cold solve along the load path.
pub fn paper_formulation(robot: &Robot<f64>, load: &Load<f64>) -> Outcome {
    let solver = match Solver::<f64, NODES>::new(robot) {
        Ok(s) => s,
        Err(e) => return Outcome::Failed(e.to_string()),
    };
    match solver.solve(load) {
        Ok(s) if s.snap_throughs > 0 => Outcome::Snapped,
        Ok(s) => {
            let t = s.tip();
            Outcome::Tip((t.x_m, t.y_m))
        }
        Err(e) => Outcome::Failed(e.to_string()),
    }
}

/// The accurate formulation ([`ancf_core::Formulation::Accurate`]): a cold solve along the
/// load path, as [`paper_formulation`].
pub fn accurate_formulation(robot: &Robot<f64>, load: &Load<f64>) -> Outcome {
    paper_formulation(
        &robot.with_formulation(ancf_core::Formulation::Accurate),
        load,
    )
}

/// One case kept in the study, with its exact tip.
#[derive(Clone, Debug)]
pub struct Kept {
    /// The case.
    pub case: Case,
    /// The exact tip, m.
    pub reference: Point,
}

/// The worst error of one formulation on one group at one element count.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupErrors {
    /// Largest `|tip − exact|` over the group's cases, m (NaN if none was solved).
    pub worst_m: f64,
    /// The same over the case's flexible length `L`.
    pub worst_per_length: f64,
    /// Which case it was.
    pub worst_case: String,
    /// Cases solved.
    pub solved: usize,
    /// Cases the formulation did not solve (name and reason).
    pub failed: Vec<(String, String)>,
}

/// The kept cases of all groups and the skipped ones.
#[derive(Clone, Debug)]
pub struct Study {
    /// The cases measured, with their exact tips.
    pub kept: Vec<Kept>,
    /// Cases left out of every column, with the reason.
    pub skipped: Vec<(String, String)>,
}

impl Study {
    /// Builds every group, solves the exact references, and skips the cases whose exact
    /// equilibrium loses stability or where the paper formulation snaps through at any
    /// count of [`ELEMENT_COUNTS`].
    pub fn new() -> Study {
        let mut kept = Vec::new();
        let mut skipped = Vec::new();
        for group in Group::ALL {
            'case: for case in cases(group) {
                let reference = match case.rod().solve() {
                    Ok(s) if s.stable => (s.tip.x_m, s.tip.y_m),
                    Ok(_) => {
                        skipped.push((case.name, "exact equilibrium unstable".into()));
                        continue;
                    }
                    Err(e @ KirchhoffError::LostStability { .. }) => {
                        skipped.push((case.name, format!("exact: {e}")));
                        continue;
                    }
                    Err(e) => panic!("{}: the exact reference failed: {e}", case.name),
                };
                for n in ELEMENT_COUNTS {
                    if paper_formulation(&case.robot(n), &case.load()) == Outcome::Snapped {
                        skipped.push((case.name, format!("paper formulation snaps at {n} el")));
                        continue 'case;
                    }
                }
                kept.push(Kept { case, reference });
            }
        }
        Study { kept, skipped }
    }

    /// The kept cases of one group.
    pub fn group(&self, group: Group) -> impl Iterator<Item = &Kept> {
        self.kept.iter().filter(move |k| k.case.group == group)
    }

    /// The worst tip error of `solve` on `group` with `elements` elements per section.
    /// `solve` gets the case too (a peer's results are looked up by its name).
    pub fn group_errors(
        &self,
        group: Group,
        elements: usize,
        mut solve: impl FnMut(&Case, &Robot<f64>, &Load<f64>) -> Outcome,
    ) -> GroupErrors {
        let mut out = GroupErrors {
            worst_m: f64::NAN,
            worst_per_length: f64::NAN,
            worst_case: String::new(),
            solved: 0,
            failed: Vec::new(),
        };
        for k in self.group(group) {
            let c = &k.case;
            match solve(c, &c.robot(elements), &c.load()) {
                Outcome::Tip((x, y)) => {
                    out.solved += 1;
                    let e = (x - k.reference.0).hypot(y - k.reference.1);
                    if out.worst_m.is_nan() || e > out.worst_m {
                        out.worst_m = e;
                        out.worst_per_length = e / c.length_m();
                        out.worst_case = c.name.clone();
                    }
                }
                Outcome::Snapped => out.failed.push((c.name.clone(), "snapped".into())),
                Outcome::Failed(why) => out.failed.push((c.name.clone(), why)),
            }
        }
        out
    }
}

impl Default for Study {
    fn default() -> Self {
        Study::new()
    }
}

/// Observed convergence order between two element counts `n` and `2n`: `log₂(e_n / e_2n)`.
pub fn order(coarse: f64, fine: f64) -> f64 {
    (coarse / fine).log2()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{arc_tip, elastica_tip_load};

    /// The exact references of (a) and (b) against the closed forms of this crate.
    #[test]
    fn references_match_the_closed_forms() {
        let study = Study::new();
        for k in study.group(Group::EndMoment) {
            let s = &k.case.sections[0];
            let (x, y) = arc_tip(s.length_m, s.torque_n_m * s.length_m / s.ei_n_m2);
            assert!((x - k.reference.0).hypot(y - k.reference.1) < 1e-13);
        }
        for k in study.group(Group::TipLoad) {
            let (x, y, _) = elastica_tip_load(-k.case.tip_force_y_n);
            assert!((x - k.reference.0).hypot(y - k.reference.1) < 1e-12);
        }
        let counts: Vec<usize> = Group::ALL.iter().map(|&g| study.group(g).count()).collect();
        assert_eq!(&counts[..3], &[3, 5, 6]);
        assert_eq!(counts[3] + study.skipped.len(), 54, "{:?}", study.skipped);
    }

    /// A few numbers of the table against independent bounds: the README's accuracy section
    /// (1.8e-5 L at PL²/EI = 1 with 8 elements on the 0.1528 m section; the elastica is
    /// scale-free at a fixed `EA l²/EI`), and convergence with refinement on every group.
    #[test]
    fn table_numbers_within_independent_bounds() {
        let study = Study::new();
        let one = Study {
            kept: study
                .kept
                .iter()
                .filter(|k| k.case.name == "PL²/EI = 1")
                .cloned()
                .collect(),
            skipped: vec![],
        };
        let e = one.group_errors(Group::TipLoad, 8, |_, r, l| paper_formulation(r, l));
        assert!(
            e.worst_per_length < 1e-4 && e.worst_per_length > 1e-6,
            "{e:?}"
        );
        for g in Group::ALL {
            let errors: Vec<GroupErrors> = ELEMENT_COUNTS
                .iter()
                .map(|&n| study.group_errors(g, n, |_, r, l| paper_formulation(r, l)))
                .collect();
            for e in &errors {
                assert!(e.failed.is_empty(), "{g:?}: {:?}", e.failed);
            }
            // Refining from 4 to 16 elements gains at least a factor 8 (order ≥ 1.5).
            assert!(
                errors[1].worst_m > 8.0 * errors[3].worst_m,
                "{g:?}: {errors:?}"
            );
            assert!(errors[3].worst_per_length < 1e-3, "{g:?}: {errors:?}");
        }
    }
}
