//! Bench tests from a CSV table ([`crate::csv`]): a header naming the columns (any order and
//! case, extra columns ignored), one test per row. A column named in another unit
//! (`deflection_mm`, `angle_rad`) is refused with the unit it should have.

use ancf_core::identify::{BendingTest, LoadingTest};

use super::chambers::bending_test;
use super::TestSource;
use crate::csv::{Row, Table};
use crate::error::{Error, Result};

/// The quantities a column may be given as, with the unit the format wants and others a
/// user might write: a column in another unit is refused by name (mixed units).
const UNIT_ALTERNATIVES: [(&str, &str, &[&str]); 5] = [
    ("tip_mass", "kg", &["g", "mg", "lb"]),
    ("deflection", "m", &["mm", "cm", "um", "in"]),
    ("pressure", "kpa", &["pa", "mpa", "bar", "mbar", "psi"]),
    ("angle", "deg", &["rad", "mrad"]),
    ("chamber", "", &[]),
];

/// Why the header lacks `wanted`: another unit of it, or nothing like it.
fn missing_column(label: &str, wanted: &str, names: &[String]) -> String {
    for (stem, unit, others) in UNIT_ALTERNATIVES {
        let expected = if unit.is_empty() {
            stem.to_string()
        } else {
            format!("{stem}_{unit}")
        };
        if expected != wanted {
            continue;
        }
        for o in others {
            let alt = format!("{stem}_{o}");
            if names.contains(&alt) {
                return format!(
                    "{label}: column {alt} is in other units than the format's {wanted}: convert it to {unit} (mixed units are refused rather than guessed)"
                );
            }
        }
    }
    format!(
        "{label}: no column {wanted} in the header (found: {})",
        names.join(",")
    )
}

/// The columns `wanted`, found by name in any case.
fn columns(t: &Table, wanted: &[&str]) -> Result<Vec<usize>> {
    let names: Vec<String> = t.columns.iter().map(|c| c.to_ascii_lowercase()).collect();
    wanted
        .iter()
        .map(|w| {
            names
                .iter()
                .position(|n| n == w)
                .ok_or_else(|| Error::invalid(missing_column(&t.label, w, &names)))
        })
        .collect()
}

/// The tests of a table: `make` of the numbers in the columns `wanted` of each row. Not a
/// number is refused here; NaN and infinities go on to the fit, which names the test.
fn read<T, const K: usize>(
    t: &Table,
    wanted: [&str; K],
    make: impl Fn(&Row, [f64; K]) -> Result<T>,
) -> Result<(Vec<T>, TestSource)> {
    let cols = columns(t, &wanted)?;
    let tests = t
        .rows
        .iter()
        .map(|row| {
            let mut v = [0.0; K];
            for ((x, w), &k) in v.iter_mut().zip(wanted).zip(&cols) {
                let field = &row.fields[k];
                *x = field.parse::<f64>().map_err(|_| {
                    Error::invalid(format!(
                        "{}:{}: {w} = {field:?} is not a number",
                        t.label, row.line
                    ))
                })?;
            }
            make(row, v)
        })
        .collect::<Result<_>>()?;
    let source = TestSource {
        label: t.label.clone(),
        lines: t.rows.iter().map(|r| r.line).collect(),
    };
    Ok((tests, source))
}

/// Loading tests: columns `tip_mass_kg,deflection_m`.
pub fn read_loading_tests(t: &Table) -> Result<(Vec<LoadingTest>, TestSource)> {
    read(t, ["tip_mass_kg", "deflection_m"], |_, [m, y]| {
        Ok(LoadingTest {
            tip_mass_kg: m,
            deflection_m: y,
        })
    })
}

/// Bending tests: columns `chamber,pressure_kpa,angle_deg`.
pub fn read_bending_tests(t: &Table) -> Result<(Vec<BendingTest>, TestSource)> {
    read(
        t,
        ["chamber", "pressure_kpa", "angle_deg"],
        |row, [c, p, a]| bending_test(&format!("{}:{}", t.label, row.line), c, p, a),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_are_found_in_any_case_and_units_are_checked() {
        let t = Table::parse(
            "# bench\nTip_Mass_kg,deflection_m,note\n0.03,-0.02,x\n\n0.05,-0.04,y\n",
            "l.csv",
        )
        .unwrap();
        let (tests, src) = read_loading_tests(&t).unwrap();
        assert_eq!(tests.len(), 2);
        assert_eq!(src.lines, [3, 5]);
        let t = Table::parse("tip_mass_kg,deflection_mm\n0.03,-47\n", "mm.csv").unwrap();
        let e = read_loading_tests(&t).unwrap_err();
        assert!(
            e.message.contains("deflection_mm") && e.message.contains("convert it to m"),
            "{e}"
        );
        let t = Table::parse("tip_mass_kg,deflection_m\n0.03,abc\n", "g.csv").unwrap();
        let e = read_loading_tests(&t).unwrap_err();
        assert_eq!(e.message, "g.csv:2: deflection_m = \"abc\" is not a number");
        let t = Table::parse(
            "chamber,pressure_kpa,angle_deg\n1,50,20\n1.5,100,40\n",
            "b.csv",
        )
        .unwrap();
        let e = read_bending_tests(&t).unwrap_err();
        assert!(
            e.message
                .starts_with("b.csv:3: chamber 1.5 is not a chamber number"),
            "{e}"
        );
    }
}
