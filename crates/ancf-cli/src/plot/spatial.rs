//! `ancf forward --svg` for a spatial robot: the backbone in three orthographic projections
//! side by side (x–z, y–z, x–y), each panel with equal axis scales so curvature looks as it
//! is and all three at the same scale so lengths compare across panels.

use std::fmt::Write as _;

use super::{SECTION_COLOURS, TIP_COLOUR};

/// Panel size, px.
const PANEL: f64 = 300.0;
/// Margin around each panel's drawing, px.
const MARGIN: f64 = 30.0;

/// The SVG of a spatial backbone: `sections` holds each section's points `[x, y, z]`, m
/// (base first), `tip` the tip, `title` what was applied.
pub fn spatial_svg(sections: &[Vec<[f64; 3]>], tip: [f64; 3], title: &str) -> String {
    let all: Vec<[f64; 3]> = sections.iter().flatten().copied().chain([tip]).collect();
    // One scale for the three panels: the largest extent over the three axes.
    let lo = [0, 1, 2].map(|a| all.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min));
    let hi = [0, 1, 2].map(|a| all.iter().map(|p| p[a]).fold(f64::NEG_INFINITY, f64::max));
    let span = (0..3).map(|a| hi[a] - lo[a]).fold(1e-3, f64::max);
    let scale = (PANEL - 2.0 * MARGIN) / span;
    let mid = [0, 1, 2].map(|a| (lo[a] + hi[a]) / 2.0);
    let width = 3.0 * PANEL;
    let height = PANEL + 40.0;
    let mut o = String::new();
    // Writing to a String cannot fail.
    let _ = (|| -> std::fmt::Result {
        writeln!(
            o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}">"#
        )?;
        writeln!(o, r#"<rect width="100%" height="100%" fill="white"/>"#)?;
        writeln!(
            o,
            r#"<text x="{}" y="20" font-family="sans-serif" font-size="14" text-anchor="middle">{}</text>"#,
            width / 2.0,
            escape(title)
        )?;
        for (k, (h, v, name)) in [(0, 2, "x–z"), (1, 2, "y–z"), (0, 1, "x–y")]
            .into_iter()
            .enumerate()
        {
            let x0 = k as f64 * PANEL;
            let y0 = 40.0;
            let map = |p: &[f64; 3]| {
                (
                    x0 + PANEL / 2.0 + (p[h] - mid[h]) * scale,
                    y0 + PANEL / 2.0 - (p[v] - mid[v]) * scale,
                )
            };
            writeln!(
                o,
                r##"<rect x="{}" y="{y0}" width="{}" height="{}" fill="none" stroke="#999"/>"##,
                x0 + 5.0,
                PANEL - 10.0,
                PANEL - 10.0
            )?;
            let axis = ["x", "y", "z"];
            writeln!(
                o,
                r#"<text x="{}" y="{}" font-family="sans-serif" font-size="12">{name} ({} right, {} up; {:.0} mm across)</text>"#,
                x0 + 12.0,
                y0 + 16.0,
                axis[h],
                axis[v],
                (PANEL - 10.0) / scale * 1e3
            )?;
            for (i, pts) in sections.iter().enumerate() {
                let c = SECTION_COLOURS[i % SECTION_COLOURS.len()];
                let path: Vec<String> = pts
                    .iter()
                    .map(|p| {
                        let (a, b) = map(p);
                        format!("{a:.2},{b:.2}")
                    })
                    .collect();
                writeln!(
                    o,
                    r#"<polyline points="{}" fill="none" stroke="rgb({},{},{})" stroke-width="3"/>"#,
                    path.join(" "),
                    c.0,
                    c.1,
                    c.2
                )?;
            }
            let (a, b) = map(&tip);
            writeln!(
                o,
                r#"<circle cx="{a:.2}" cy="{b:.2}" r="4" fill="rgb({},{},{})"/>"#,
                TIP_COLOUR.0, TIP_COLOUR.1, TIP_COLOUR.2
            )?;
        }
        writeln!(o, "</svg>")
    })();
    o
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
