//! The spatial peer cases (issue 14, part 6): rods of `ancf_suite::spatial` with their exact
//! answers (the shooting reference, ~1e-13 m), written as JSON for the peer script
//! `scripts/peer/exudyn_spatial.py`. Shared by the example and by
//! `tests/spatial_peer_cases.rs`, which checks the closed-form groups.

use ancf_suite::spatial::{
    quat_from_matrix, quat_to_matrix, Mat3, Quat, Rod, Section, Shape, Vec3,
};

/// Flexural rigidity of the single-section cases, N·m² (the paper's section 1).
pub const EI: f64 = 0.0231;
/// Length of the single-section cases, m (the paper's flexible length).
pub const L: f64 = 0.1528;
/// Section length of the robot cases, m (the paper's 0.1528 m plus its two 11 mm plates).
pub const ROBOT_SECTION_M: f64 = 0.175;
/// EI of the robot's sections, N·m² (examples/robots/paper.toml).
pub const ROBOT_EI: [f64; 2] = [0.0231, 0.0184];
/// Torque per pressure of one chamber, m³ (the paper's positive coefficients).
pub const ROBOT_COEFFICIENT_M3: [f64; 2] = [1.23e-6, 1.44e-6];
/// Chamber angles around the section axis, from `d₁` towards `d₂`, degrees.
pub const CHAMBER_DEG: [f64; 3] = [0.0, 120.0, 240.0];
/// Gravity, m/s².
pub const G: f64 = 9.81;

/// The case groups, in table order.
pub const GROUPS: [(&str, &str); 4] = [
    (
        "a",
        "arcs in arbitrary planes under a pure end moment (L = 0.1528 m, EI = 0.0231 N·m², \
         GJ = EI/1.5), 90°/180°/270°/360°",
    ),
    (
        "b",
        "Kirchhoff's helices under a combined bending/twisting end moment, alone or with \
         Love's axial force (same rod, GJ = EI/1.5 and EI/3)",
    ),
    (
        "c",
        "cantilever pre-curved horizontally by a chamber, bent out of its plane (and twisted) \
         by its own weight, 0.5/1/2 kg/m",
    ),
    (
        "d",
        "two-section robot (2 × 0.175 m, EI 0.0231/0.0184 N·m², GJ = EI/1.5, 0.5 kg/m, \
         chambers at 0°/120°/240°), hanging and horizontal, 0/30/60 g, 8 pressure sets",
    ),
];

/// One case: the rod, its group and its exact answer.
pub struct Case {
    /// Unique name.
    pub name: String,
    /// Group letter (see [`GROUPS`]).
    pub group: &'static str,
    /// The rod (no plates: sections are flexible end to end).
    pub rod: Rod,
    /// Chamber pressures per section, kPa (robot cases; documentation only, the moments are
    /// in the rod).
    pub pressures_kpa: Option<[[f64; 3]; 2]>,
    /// The exact solution.
    pub exact: Shape,
}

fn col(r: &Mat3, j: usize) -> Vec3 {
    [r[0][j], r[1][j], r[2][j]]
}

fn from_columns(a: Vec3, b: Vec3, c: Vec3) -> Mat3 {
    [[a[0], b[0], c[0]], [a[1], b[1], c[1]], [a[2], b[2], c[2]]]
}

fn cross(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn scale(k: f64, a: Vec3) -> Vec3 {
    [k * a[0], k * a[1], k * a[2]]
}

fn add(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// A fixed, "arbitrary" base orientation: z-y-x angles (rad) to a quaternion.
fn zyx(z: f64, y: f64, x: f64) -> Quat {
    let (sz, cz) = (0.5 * z).sin_cos();
    let (sy, cy) = (0.5 * y).sin_cos();
    let (sx, cx) = (0.5 * x).sin_cos();
    [
        cz * cy * cx + sz * sy * sx,
        cz * cy * sx - sz * sy * cx,
        cz * sy * cx + sz * cy * sx,
        sz * cy * cx - cz * sy * sx,
    ]
}

/// Orientations used by the closed-form groups (none aligned with the axes).
const ORIENTATIONS: [[f64; 3]; 3] = [[0.3, -0.7, 1.1], [2.0, 0.4, -0.6], [-1.2, 1.3, 0.2]];

/// Arc of `deg` under a pure end moment in the cross-section direction at `phi` from `d₁`.
pub fn arc_case(deg: f64, orientation: usize, phi: f64) -> Rod {
    let [z, y, x] = ORIENTATIONS[orientation];
    let q = zyx(z, y, x);
    let r0 = quat_to_matrix(&q);
    let e = add(scale(phi.cos(), col(&r0, 0)), scale(phi.sin(), col(&r0, 1)));
    let kappa = deg.to_radians() / L;
    Rod::new(vec![Section::new(L, EI, EI / 1.5)], q)
        .with_base_position([0.1, -0.2, 0.3])
        .with_tip_wrench([0.0; 3], scale(EI * kappa, e))
}

/// The arc's closed form: tip position `r₀ + (sin κL d₃ + (1 − cos κL) ê × d₃)/κ` (used by
/// the test).
#[allow(dead_code)]
pub fn arc_tip_closed_form(rod: &Rod) -> Vec3 {
    let m = rod.tip_moment_n_m;
    let k_ei = (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]).sqrt();
    let kappa = k_ei / EI;
    let e = scale(1.0 / k_ei, m);
    let d3 = col(&quat_to_matrix(&rod.base_orientation), 2);
    let kl = kappa * L;
    add(
        rod.base_position_m,
        scale(
            1.0 / kappa,
            add(scale(kl.sin(), d3), scale(1.0 - kl.cos(), cross(e, d3))),
        ),
    )
}

/// Helix under a dead end moment `M = EI Ω m̂` with `m̂` at `beta_deg` to the base tangent.
fn helix_case(omega: f64, beta_deg: f64, gj_ratio: f64, orientation: usize) -> Rod {
    let [z, y, x] = ORIENTATIONS[orientation];
    let q = zyx(z, y, x);
    let r0 = quat_to_matrix(&q);
    let b = beta_deg.to_radians();
    let mhat = add(scale(b.cos(), col(&r0, 2)), scale(b.sin(), col(&r0, 0)));
    Rod::new(vec![Section::new(L, EI, EI * gj_ratio)], q)
        .with_tip_wrench([0.0; 3], scale(EI * omega, mhat))
}

/// Kirchhoff's helix under an axial wrench (Love §§270–271): the frame turns rigidly about
/// `e_z` at `Ω`, tangent at `β` to the axis, `u₃ = Ω cos β`; it is held by the axial force
/// `(GJ − EI) Ω u₃ e_z` and the moment `EI Ω e_z + (GJ − EI) u₃ d₃(L)` at the tip. Returns
/// the rod and the closed-form tip `(a (cos ΩL − 1), a sin ΩL, L cos β)`, `a = sin β / Ω`.
pub fn love_helix(gj_ratio: f64, omega: f64, beta_deg: f64) -> (Rod, Vec3) {
    let gj = EI * gj_ratio;
    let b = beta_deg.to_radians();
    let d3 = [0.0, b.sin(), b.cos()];
    let d1 = [1.0, 0.0, 0.0];
    let r0 = from_columns(d1, cross(d3, d1), d3);
    let (s, c) = (omega * L).sin_cos();
    // d₃(L) = Rot(e_z, ΩL) d₃(0).
    let d3_l = [-s * d3[1], c * d3[1], d3[2]];
    let u3 = omega * b.cos();
    let force = [0.0, 0.0, (gj - EI) * omega * u3];
    let moment = add([0.0, 0.0, EI * omega], scale((gj - EI) * u3, d3_l));
    let rod = Rod::new(vec![Section::new(L, EI, gj)], quat_from_matrix(&r0))
        .with_tip_wrench(force, moment);
    let a = b.sin() / omega;
    (rod, [a * (c - 1.0), a * s, L * b.cos()])
}

/// The robot: two 0.175 m sections, three chambers each, mounted hanging or horizontal.
pub fn robot(horizontal: bool, payload_kg: f64, p_kpa: [[f64; 3]; 2]) -> Rod {
    let sections = (0..2)
        .map(|k| {
            let mut s =
                Section::new(ROBOT_SECTION_M, ROBOT_EI[k], ROBOT_EI[k] / 1.5).with_density(0.5);
            for (j, deg) in CHAMBER_DEG.iter().enumerate() {
                s = s.with_chamber(
                    deg.to_radians(),
                    ROBOT_COEFFICIENT_M3[k] * p_kpa[k][j] * 1e3,
                );
            }
            s
        })
        .collect();
    // Hanging: d₃ = −e_z, d₁ = e_x; horizontal: d₃ = e_x, d₁ = e_z (chamber 0 on top).
    let (d1, d3) = if horizontal {
        ([0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    } else {
        ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0])
    };
    let q = quat_from_matrix(&from_columns(d1, cross(d3, d1), d3));
    Rod::new(sections, q)
        .with_gravity([0.0, 0.0, -G])
        .with_payload(payload_kg)
}

/// The robot's pressure sets, kPa per chamber (0°, 120°, 240°) per section: planar and
/// out-of-plane combinations, all non-negative, at most 200 kPa. The last one curls both
/// sections towards `d₁` with the planar 200 kPa moment: mounted horizontally (chamber 0 on
/// top) it curls up, the arm that tips sideways under a payload at `GJ = EI/1.5`.
pub const PRESSURE_SETS: [[[f64; 3]; 2]; 8] = [
    [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
    [[200.0, 0.0, 0.0], [200.0, 0.0, 0.0]],
    [[200.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
    [[200.0, 0.0, 0.0], [0.0, 200.0, 0.0]],
    [[100.0, 200.0, 0.0], [0.0, 50.0, 150.0]],
    [[0.0, 0.0, 200.0], [200.0, 100.0, 0.0]],
    [[150.0, 150.0, 0.0], [0.0, 0.0, 200.0]],
    [[0.0, 200.0, 200.0], [0.0, 200.0, 200.0]],
];

/// All cases with their exact answers. Errors of the reference are cases' bugs, so they
/// panic with the case's name.
pub fn all() -> Vec<Case> {
    let mut out = Vec::new();
    let mut push = |name: String, group, rod: Rod, p| {
        let exact = rod
            .solve()
            .unwrap_or_else(|e| panic!("{name}: exact reference: {e}"));
        out.push(Case {
            name,
            group,
            rod,
            pressures_kpa: p,
            exact,
        });
    };
    for (i, deg) in [90.0, 180.0, 270.0, 360.0].into_iter().enumerate() {
        let phi = 0.7 + 1.9 * i as f64;
        push(format!("arc {deg}°"), "a", arc_case(deg, i % 3, phi), None);
    }
    for (omega, beta, ratio, o) in [
        (10.0, 60.0, 1.0 / 1.5, 0),
        (20.0, 45.0, 1.0 / 1.5, 1),
        (15.0, 30.0, 1.0 / 3.0, 2),
    ] {
        push(
            format!(
                "helix Ω = {omega} rad/m, β = {beta}°, GJ = EI/{:.1}",
                1.0 / ratio
            ),
            "b",
            helix_case(omega, beta, ratio, o),
            None,
        );
    }
    for (ratio, omega, beta) in [(1.0 / 1.5, 15.0, 50.0), (1.0 / 3.0, 20.0, 70.0)] {
        push(
            format!(
                "Love helix Ω = {omega} rad/m, β = {beta}°, GJ = EI/{:.1}",
                1.0 / ratio
            ),
            "b",
            love_helix(ratio, omega, beta).0,
            None,
        );
    }
    for (deg, kg_m) in [(90.0f64, 0.5), (90.0, 1.0), (180.0, 0.5), (180.0, 2.0)] {
        // d₁ = e_z, d₂ = −e_y, d₃ = e_x: the moment (EI κ, 0, 0) curves it towards +y in the
        // horizontal plane; gravity −e_z bends it down and twists it.
        let r0 = from_columns([0.0, 0.0, 1.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]);
        let kappa = deg.to_radians() / L;
        let s = Section::new(L, EI, EI / 1.5)
            .with_density(kg_m)
            .with_moment([EI * kappa, 0.0, 0.0]);
        let rod = Rod::new(vec![s], quat_from_matrix(&r0)).with_gravity([0.0, 0.0, -G]);
        push(format!("curved {deg}°, {kg_m} kg/m"), "c", rod, None);
    }
    for horizontal in [false, true] {
        for grams in [0.0, 30.0, 60.0] {
            for p in PRESSURE_SETS {
                let name = format!(
                    "{}, {grams} g, {:?}/{:?} kPa",
                    if horizontal { "horizontal" } else { "hanging" },
                    p[0],
                    p[1]
                );
                push(name, "d", robot(horizontal, grams * 1e-3, p), Some(p));
            }
        }
    }
    out
}

fn vec_json(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn rows_json(m: &Mat3) -> String {
    let rows: Vec<String> = m.iter().map(|r| vec_json(r)).collect();
    format!("[{}]", rows.join(", "))
}

impl Case {
    /// The case as one JSON object (what the peer script reads; keys name their units).
    pub fn to_json(&self) -> String {
        let r = &self.rod;
        let sections: Vec<String> = r
            .sections
            .iter()
            .map(|s| {
                format!(
                    "{{\"length_m\": {:?}, \"ei_n_m2\": {:?}, \"gj_n_m2\": {:?}, \
                     \"linear_density_kg_m\": {:?}, \"moment_n_m\": {}}}",
                    s.length_m,
                    s.ei_n_m2,
                    s.gj_n_m2,
                    s.linear_density_kg_m,
                    vec_json(&s.moment_n_m)
                )
            })
            .collect();
        let pressures = self.pressures_kpa.map_or("null".to_string(), |p| {
            format!("[{}, {}]", vec_json(&p[0]), vec_json(&p[1]))
        });
        format!(
            "{{\"name\": \"{}\", \"group\": \"{}\", \"sections\": [{}], \
             \"base_position_m\": {}, \"base_rotation\": {}, \"gravity_m_s2\": {}, \
             \"payload_kg\": {:?}, \"tip_force_n\": {}, \"tip_moment_n_m\": {}, \
             \"pressures_kpa\": {}, \"length_m\": {:?}, \"exact_tip_m\": {}, \
             \"exact_tip_rotation\": {}, \"exact_stable\": {}}}",
            self.name,
            self.group,
            sections.join(", "),
            vec_json(&r.base_position_m),
            rows_json(&quat_to_matrix(&r.base_orientation)),
            vec_json(&r.gravity_m_s2),
            r.payload_kg,
            vec_json(&r.tip_force_n),
            vec_json(&r.tip_moment_n_m),
            pressures,
            r.length_m(),
            vec_json(&self.exact.tip.position_m),
            rows_json(&self.exact.tip.rotation()),
            self.exact.stable
        )
    }
}

/// The whole file: `{"cases": [...]}`.
pub fn to_json(cases: &[Case]) -> String {
    let items: Vec<String> = cases.iter().map(Case::to_json).collect();
    format!("{{\"cases\": [\n{}\n]}}\n", items.join(",\n"))
}
