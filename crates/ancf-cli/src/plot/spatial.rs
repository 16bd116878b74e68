//! `ancf forward --svg` for a spatial robot: the backbone in three orthographic projections
//! side by side (x–z, y–z, x–y), each panel with equal axis scales so curvature looks as it
//! is and all three at the same scale so lengths compare across panels. [`Views`] is that
//! layout, shared with the spatial track drawing ([`super::spatial_track`]).

use std::fmt::Write as _;

use super::{SECTION_COLOURS, TIP_COLOUR};

/// Panel size, px.
const PANEL: f64 = 300.0;
/// Margin around each panel's drawing, px.
const MARGIN: f64 = 30.0;
/// Height of the title band above the panels, px.
const TOP: f64 = 40.0;

/// The three projections: horizontal and vertical axis (0 = x, 1 = y, 2 = z) and name.
pub const PROJECTIONS: [(usize, usize, &str); 3] = [(0, 2, "x–z"), (1, 2, "y–z"), (0, 1, "x–y")];

/// Three orthographic panels at one scale, fitted to a set of points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Views {
    /// Pixels per metre (all panels).
    pub scale: f64,
    /// The centre of the points' bounding box, m: drawn at each panel's centre.
    pub mid: [f64; 3],
}

impl Views {
    /// The views of `points` (the largest extent over the three axes fills a panel less its
    /// margins; at least 1 mm).
    pub fn fit(points: impl Iterator<Item = [f64; 3]> + Clone) -> Views {
        let lo = [0, 1, 2].map(|a| points.clone().map(|p| p[a]).fold(f64::INFINITY, f64::min));
        let hi = [0, 1, 2].map(|a| {
            points
                .clone()
                .map(|p| p[a])
                .fold(f64::NEG_INFINITY, f64::max)
        });
        let span = (0..3).map(|a| hi[a] - lo[a]).fold(1e-3, f64::max);
        Views {
            scale: (PANEL - 2.0 * MARGIN) / span,
            mid: [0, 1, 2].map(|a| (lo[a] + hi[a]) / 2.0),
        }
    }

    /// Width of the drawing, px.
    pub fn width(&self) -> f64 {
        3.0 * PANEL
    }

    /// Height of the drawing, px.
    pub fn height(&self) -> f64 {
        PANEL + TOP
    }

    /// The centre of panel `k`, px: where [`Views::mid`] is drawn.
    pub fn centre_px(&self, k: usize) -> (f64, f64) {
        (k as f64 * PANEL + PANEL / 2.0, TOP + PANEL / 2.0)
    }

    /// Point `p` (m) in panel `k`, px.
    pub fn map(&self, k: usize, p: &[f64; 3]) -> (f64, f64) {
        let (h, v, _) = PROJECTIONS[k];
        let (cx, cy) = self.centre_px(k);
        (
            cx + (p[h] - self.mid[h]) * self.scale,
            cy - (p[v] - self.mid[v]) * self.scale,
        )
    }

    /// A polyline's `points` attribute in panel `k` (0.01 px).
    pub fn points_attr(&self, k: usize, pts: &[[f64; 3]]) -> String {
        let path: Vec<String> = pts
            .iter()
            .map(|p| {
                let (a, b) = self.map(k, p);
                format!("{a:.2},{b:.2}")
            })
            .collect();
        path.join(" ")
    }

    /// The SVG's opening: the element, a white background, the title.
    pub fn open(&self, o: &mut String, title: &str) -> std::fmt::Result {
        let (width, height) = (self.width(), self.height());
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
        )
    }

    /// Panel `k`'s frame and its label (the axes and the width in mm).
    pub fn frame(&self, o: &mut String, k: usize) -> std::fmt::Result {
        let (h, v, name) = PROJECTIONS[k];
        let x0 = k as f64 * PANEL;
        let y0 = TOP;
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
            (PANEL - 10.0) / self.scale * 1e3
        )
    }
}

/// The SVG of a spatial backbone: `sections` holds each section's points `[x, y, z]`, m
/// (base first), `tip` the tip, `title` what was applied.
pub fn spatial_svg(sections: &[Vec<[f64; 3]>], tip: [f64; 3], title: &str) -> String {
    let all: Vec<[f64; 3]> = sections.iter().flatten().copied().chain([tip]).collect();
    let views = Views::fit(all.iter().copied());
    let mut o = String::new();
    // Writing to a String cannot fail.
    let _ = (|| -> std::fmt::Result {
        views.open(&mut o, title)?;
        for k in 0..PROJECTIONS.len() {
            views.frame(&mut o, k)?;
            for (i, pts) in sections.iter().enumerate() {
                let c = SECTION_COLOURS[i % SECTION_COLOURS.len()];
                writeln!(
                    o,
                    r#"<polyline points="{}" fill="none" stroke="rgb({},{},{})" stroke-width="3"/>"#,
                    views.points_attr(k, pts),
                    c.0,
                    c.1,
                    c.2
                )?;
            }
            let (a, b) = views.map(k, &tip);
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

/// Text for an SVG element.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
