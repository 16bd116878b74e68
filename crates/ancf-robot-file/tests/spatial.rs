//! Spatial robot files: parsing, defaults, round trip and every refusal (one line naming the
//! key and the file).

use std::path::PathBuf;

use ancf_robot_file::spatial::{
    load_spatial, parse_spatial_robot, zyx_deg_to_quaternion, SpatialRobotFile,
    DEFAULT_ORIENTATION_QUATERNION,
};
use ancf_robot_file::{load, parse_robot};

const EXAMPLE: &str = include_str!("../../../examples/robots/spatial-three-chamber.toml");

const MINIMAL: &str = "dimensions = 3
[[section]]
length_m = 0.15
ei_n_m2 = 0.03
linear_density_kg_m = 0.5
max_pressure_kpa = 200.0
[[section.chamber]]
angle_deg = 0.0
coefficient_m3 = 1e-6
[[section.chamber]]
angle_deg = 120.0
coefficient_m3 = 1e-6
[[section.chamber]]
angle_deg = 240.0
coefficient_m3 = 1e-6
";

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ancf-spatial-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_example_parses_with_the_papers_sections() {
    let spec = parse_spatial_robot(EXAMPLE).unwrap();
    let s = spec.robot.sections();
    assert_eq!(s.len(), 2);
    assert_eq!(s[0].chambers, 3);
    assert_eq!(s[0].length_m, 0.1528);
    assert_eq!(s[1].ei_n_m2, 0.0184);
    assert_eq!(
        s[0].chamber[1].angle_rad,
        120.0 / 180.0 * std::f64::consts::PI
    );
    assert_eq!(spec.max_pressure_kpa, vec![200.0, 200.0]);
    assert_eq!(spec.chamber_limits_kpa(), vec![200.0; 6]);
    // One chamber at 200 kPa makes the planar chamber 1's torque (the comment's claim).
    let m = spec
        .robot
        .moments(&[200.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap();
    assert!((m[0].norm() - 200e3 * 1.23e-6).abs() < 1e-15);
}

#[test]
fn defaults_are_documented_ones() {
    let f = SpatialRobotFile::parse(MINIMAL).unwrap();
    assert_eq!(f.gravity_m_s2, [0.0, 0.0, -9.81]);
    assert_eq!(f.base.offset_m, 0.0);
    let spec = f.to_robot().unwrap();
    // GJ = EI / 1.5 (ν ≈ 0.5).
    assert_eq!(spec.robot.sections()[0].gj_n_m2, 0.03 / 1.5);
    assert_eq!(
        spec.robot.base_orientation(),
        DEFAULT_ORIENTATION_QUATERNION
    );
}

#[test]
fn zyx_angles_give_the_same_rotation_as_the_quaternion() {
    // Rz(z)·Ry(y)·Rx(x) against the product of the three axis quaternions, written out.
    let [z, y, x] = [30.0f64, -50.0, 110.0];
    let q = zyx_deg_to_quaternion([z, y, x]);
    let h = |d: f64| (d.to_radians() / 2.0).sin_cos();
    let mul = |a: [f64; 4], b: [f64; 4]| {
        [
            a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
        ]
    };
    let (sz, cz) = h(z);
    let (sy, cy) = h(y);
    let (sx, cx) = h(x);
    let want = mul(
        mul([cz, 0.0, 0.0, sz], [cy, 0.0, sy, 0.0]),
        [cx, sx, 0.0, 0.0],
    );
    for k in 0..4 {
        assert!((q[k] - want[k]).abs() < 1e-15, "{q:?} {want:?}");
    }
    // The default hanging orientation as angles: 180° about x.
    let text = MINIMAL.replace(
        "[[section]]",
        "[base]\norientation_zyx_deg = [0.0, 0.0, 180.0]\n[[section]]",
    );
    let o = parse_spatial_robot(&text).unwrap().robot.base_orientation();
    for k in 0..4 {
        assert!(
            (o[k] - DEFAULT_ORIENTATION_QUATERNION[k]).abs() < 1e-15,
            "{o:?}"
        );
    }
}

#[test]
fn a_rounded_quaternion_is_normalised() {
    let text = MINIMAL.replace(
        "[[section]]",
        "[base]\norientation_quaternion = [0.7071, 0.7071, 0.0, 0.0]\n[[section]]",
    );
    let o = parse_spatial_robot(&text).unwrap().robot.base_orientation();
    let n: f64 = o.iter().map(|x| x * x).sum();
    assert!((n - 1.0).abs() < 1e-15);
    assert!((o[0] - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-15);
}

#[test]
fn to_toml_reads_back_to_the_same_file_and_robot() {
    let mut f = SpatialRobotFile::parse(EXAMPLE).unwrap();
    f.sections[1].gj_n_m2 = Some(0.0101);
    f.sections[0].plate_length_m = 0.011;
    f.sections[0].plate_mass_kg = 0.013;
    f.gravity_m_s2 = [0.1, -9.8, 0.3];
    f.base.offset_m = 0.02;
    f.sections[1].chambers[2].coefficient_m3 = 1.2345678901234567e-6;
    let text = f.to_toml_string();
    let back = SpatialRobotFile::parse(&text).unwrap();
    assert_eq!(back, f);
    assert_eq!(back.to_robot().unwrap(), f.to_robot().unwrap());
    // The example's own file round-trips too, angles as well.
    let g = SpatialRobotFile::parse(EXAMPLE).unwrap();
    let mut h = g.clone();
    h.base.orientation_quaternion = None;
    h.base.orientation_zyx_deg = Some([10.0, 20.0, 30.0]);
    for x in [g, h] {
        assert_eq!(SpatialRobotFile::parse(&x.to_toml_string()).unwrap(), x);
    }
}

#[test]
fn planar_files_are_unchanged_and_accept_dimensions_2() {
    let paper = include_str!("../../../examples/robots/paper.toml");
    let planar = parse_robot(paper).unwrap();
    assert_eq!(planar, ancf_core::Robot::paper());
    let with_2 = format!("dimensions = 2\n{paper}");
    assert_eq!(parse_robot(&with_2).unwrap(), planar);
    // Written back without the key.
    let text = ancf_robot_file::RobotFile::from_robot(&planar).to_toml_string();
    assert!(!text.contains("dimensions"), "{text}");
}

/// Loads `text` from a file and returns the one-line error, which must name the file.
fn refused(name: &str, text: &str, spatial: bool) -> String {
    let path = write(name, text);
    let e = if spatial {
        load_spatial(&path).unwrap_err().to_string()
    } else {
        load(&path).unwrap_err().to_string()
    };
    assert!(e.contains(name), "{name}: {e}");
    assert!(!e.contains('\n'), "{name}: {e}");
    e
}

#[test]
fn every_refusal_is_one_line_naming_key_and_file() {
    let chamber =
        |a: f64| format!("[[section.chamber]]\nangle_deg = {a:?}\ncoefficient_m3 = 1e-6\n");
    let head = "dimensions = 3\n[[section]]\nlength_m = 0.15\nei_n_m2 = 0.03\nlinear_density_kg_m = 0.5\nmax_pressure_kpa = 200.0\n";
    let with = |angles: &[f64]| {
        let mut t = head.to_string();
        for a in angles {
            t.push_str(&chamber(*a));
        }
        t
    };
    let cases: Vec<(&str, String, &str)> = vec![
        ("coincident", with(&[0.0, 0.0, 120.0]), "same angle"),
        ("coincident_mod", with(&[0.0, 360.0, 120.0]), "same angle"),
        ("gap", with(&[0.0, 90.0, 180.0]), "gap of 180"),
        ("not_opposite", with(&[0.0, 90.0]), "not opposite"),
        ("none", with(&[]), "section 1: chamber is missing"),
        ("five", with(&[0.0, 72.0, 144.0, 216.0, 288.0]), "at most 4"),
        (
            "negative_s",
            MINIMAL.replacen("coefficient_m3 = 1e-6", "coefficient_m3 = -1e-6", 1),
            "chamber 1: coefficient_m3",
        ),
        (
            "planar_key",
            MINIMAL.replace("ei_n_m2 = 0.03", "ei_n_m2 = 0.03\nchamber_coefficients_m3 = [1e-6]"),
            "section 1: chamber_coefficients_m3 is a key of planar files",
        ),
        (
            "elements",
            MINIMAL.replace("ei_n_m2 = 0.03", "ei_n_m2 = 0.03\nelements = 4"),
            "section 1: elements is a key of planar files",
        ),
        (
            // Slope 1e-6 − 2·1e-8·p: negative past 50 kPa, so it falls on [0, 200].
            "falling_curve",
            MINIMAL.replacen("coefficient_m3 = 1e-6", "coefficient_m3 = 1e-6\nquadratic_m3_per_kpa = -1e-8", 1),
            "section 1: chamber 1: quadratic_m3_per_kpa makes a torque that does not grow on [0, max_pressure_kpa = 200.0] kPa",
        ),
        (
            // Rising at both ends (slope 1e-6 at 0, 6e-7 at 200 kPa) but falling around the
            // slope's vertex at 111 kPa (−1.1e-7): only the vertex check sees it.
            "dipping_curve",
            MINIMAL.replacen("angle_deg = 120.0\ncoefficient_m3 = 1e-6", "angle_deg = 120.0\ncoefficient_m3 = 1e-6\nquadratic_m3_per_kpa = -1e-8\ncubic_m3_per_kpa2 = 3e-11", 1),
            "section 1: chamber 2: cubic_m3_per_kpa2 makes a torque that does not grow",
        ),
        (
            // EI = 0.03 − 1e-4·3·200 = −0.03 with all three chambers at the limit.
            "softening_ei",
            MINIMAL.replace("ei_n_m2 = 0.03", "ei_n_m2 = 0.03\nei_per_kpa_n_m2 = -1e-4"),
            "section 1: ei_per_kpa_n_m2 makes EI = -0.03",
        ),
        (
            "huge_ei_per_kpa",
            MINIMAL.replace("ei_n_m2 = 0.03", "ei_n_m2 = 0.03\nei_per_kpa_n_m2 = 1e300"),
            "section 1: ei_per_kpa_n_m2 must be in",
        ),
        (
            "nan_curve",
            MINIMAL.replacen("coefficient_m3 = 1e-6", "coefficient_m3 = 1e-6\ncubic_m3_per_kpa2 = nan", 1),
            "section 1: chamber 1: cubic_m3_per_kpa2 must be in",
        ),
        (
            "huge_curve",
            MINIMAL.replacen("coefficient_m3 = 1e-6", "coefficient_m3 = 1e-6\nquadratic_m3_per_kpa = 1.0", 1),
            "section 1: chamber 1: quadratic_m3_per_kpa must be in",
        ),
        (
            "both_orientations",
            MINIMAL.replace("[[section]]", "[base]\norientation_quaternion = [1.0, 0.0, 0.0, 0.0]\norientation_zyx_deg = [0.0, 0.0, 0.0]\n[[section]]"),
            "both orientation_quaternion and orientation_zyx_deg",
        ),
        (
            "not_unit",
            MINIMAL.replace("[[section]]", "[base]\norientation_quaternion = [1.0, 1.0, 0.0, 0.0]\n[[section]]"),
            "orientation_quaternion must be a unit quaternion",
        ),
        (
            "zero_quaternion",
            MINIMAL.replace("[[section]]", "[base]\norientation_quaternion = [0.0, 0.0, 0.0, 0.0]\n[[section]]"),
            "orientation_quaternion must be a unit quaternion",
        ),
        (
            "planar_angle",
            MINIMAL.replace("[[section]]", "[base]\nangle_deg = -90.0\n[[section]]"),
            "[base] angle_deg is a key of planar files",
        ),
        (
            "scalar_gravity",
            MINIMAL.replace("dimensions = 3", "dimensions = 3\ngravity_m_s2 = 9.81"),
            "gravity_m_s2 of a spatial file is a vector",
        ),
        (
            "nan_gravity",
            MINIMAL.replace("dimensions = 3", "dimensions = 3\ngravity_m_s2 = [0.0, nan, 0.0]"),
            "gravity_m_s2",
        ),
        (
            "gj",
            MINIMAL.replace("ei_n_m2 = 0.03", "ei_n_m2 = 0.03\ngj_n_m2 = -0.01"),
            "section 1: gj_n_m2",
        ),
        (
            "length",
            MINIMAL.replace("length_m = 0.15", "length_m = 1e308"),
            "section 1: length_m",
        ),
        (
            "angle_range",
            MINIMAL.replacen("angle_deg = 0.0", "angle_deg = 1e6", 1),
            "chamber 1: angle_deg",
        ),
        (
            "typo",
            MINIMAL.replace("ei_n_m2", "ei_nm2"),
            "ei_nm2",
        ),
        (
            "no_sections",
            "dimensions = 3\n".to_string(),
            "1 to 3 [[section]] tables",
        ),
    ];
    for (name, text, want) in cases {
        let e = refused(&format!("{name}.toml"), &text, true);
        assert!(e.contains(want), "{name}: {e}");
    }
    // Spatial keys in a planar file, and a spatial file where only planar ones are read.
    let paper = include_str!("../../../examples/robots/paper.toml");
    let e = refused(
        "planar_gj.toml",
        &paper.replace("ei_n_m2 = 0.0231", "ei_n_m2 = 0.0231\ngj_n_m2 = 0.01"),
        false,
    );
    assert!(e.contains("gj_n_m2"), "{e}");
    let e = refused("spatial_as_planar.toml", MINIMAL, false);
    assert!(e.contains("dimensions = 3") && e.contains("spatial"), "{e}");
    let e = refused("dims4.toml", &format!("dimensions = 4\n{paper}"), false);
    assert!(e.contains("dimensions") && e.contains('4'), "{e}");
    let e = refused(
        "planar_dims3.toml",
        &format!("dimensions = 3\n{paper}"),
        true,
    );
    assert!(e.contains("is a key of planar files"), "{e}");
}

#[test]
fn torque_curves_are_read_round_trip_and_default_to_linear() {
    // Rising on [0, 200] kPa: slope 1e-6 − 2·2e-9·p + 3·1e-11·p² > 0 (least 8.7e-7 at 133 kPa).
    let text = MINIMAL.replacen(
        "angle_deg = 120.0\ncoefficient_m3 = 1e-6",
        "angle_deg = 120.0\ncoefficient_m3 = 1e-6\nquadratic_m3_per_kpa = -2e-9\ncubic_m3_per_kpa2 = 1e-11",
        1,
    );
    let file = SpatialRobotFile::parse(&text).unwrap();
    let spec = file.to_robot().unwrap();
    let ch = spec.robot.sections()[0].chamber;
    assert_eq!(
        (ch[1].quadratic_m3_per_kpa, ch[1].cubic_m3_per_kpa2),
        (-2e-9, 1e-11)
    );
    // The other chambers stay linear.
    for j in [0, 2] {
        assert_eq!(
            (ch[j].quadratic_m3_per_kpa, ch[j].cubic_m3_per_kpa2),
            (0.0, 0.0)
        );
    }
    // The torque at 150 kPa is the curve's, written out by hand.
    let p = 150.0;
    let want = 1000.0 * p * (1e-6 - 2e-9 * p + 1e-11 * p * p);
    assert!((ch[1].torque_n_m(p) - want).abs() <= 1e-15 * want);
    // Written and read back: the same file, the same robot; a linear file writes no curve.
    let back = SpatialRobotFile::parse(&file.to_toml_string()).unwrap();
    assert_eq!(back, file);
    assert_eq!(back.to_robot().unwrap(), spec);
    let linear = SpatialRobotFile::parse(MINIMAL).unwrap();
    assert!(!linear.to_toml_string().contains("quadratic"));
    // Explicit zeros are the linear robot exactly.
    let zeros = MINIMAL.replace(
        "coefficient_m3 = 1e-6",
        "coefficient_m3 = 1e-6\nquadratic_m3_per_kpa = 0.0\ncubic_m3_per_kpa2 = 0.0",
    );
    assert_eq!(
        parse_spatial_robot(&zeros).unwrap(),
        parse_spatial_robot(MINIMAL).unwrap()
    );
}

#[test]
fn ei_per_kpa_is_read_round_trip_and_reaches_the_core() {
    let text = MINIMAL.replace("ei_n_m2 = 0.03", "ei_n_m2 = 0.03\nei_per_kpa_n_m2 = 2e-5");
    let file = SpatialRobotFile::parse(&text).unwrap();
    let spec = file.to_robot().unwrap();
    assert_eq!(spec.robot.sections()[0].ei_per_kpa_n_m2, 2e-5);
    // EI at 100 + 50 + 0 kPa: 0.03 + 2e-5·150; GJ by the same factor of its default.
    let k = spec.robot.stiffness(&[100.0, 50.0, 0.0]).unwrap()[0];
    assert!(
        (k.x - 0.033).abs() < 1e-15 && (k.z - 0.033 / 1.5).abs() < 1e-15,
        "{k:?}"
    );
    let back = SpatialRobotFile::parse(&file.to_toml_string()).unwrap();
    assert_eq!(back, file);
    assert!(!SpatialRobotFile::parse(MINIMAL)
        .unwrap()
        .to_toml_string()
        .contains("ei_per_kpa"));
    // A softening that stays positive at the limits is accepted.
    let soft = MINIMAL.replace("ei_n_m2 = 0.03", "ei_n_m2 = 0.03\nei_per_kpa_n_m2 = -4e-5");
    assert!(parse_spatial_robot(&soft).is_ok());
}
