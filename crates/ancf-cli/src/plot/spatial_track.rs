//! `ancf track --svg` for a spatial robot: the target path and the tip path reached in the
//! three orthographic projections of `ancf forward --svg` ([`super::spatial::Views`], one
//! scale), unreachable targets ringed, branch jumps (the tip reached only by a jump) as filled
//! dots, as in the planar drawing. Kept thinned as it streams in, like the planar track
//! drawing (steps under 1/1000 of the targets' extent merge, at most a few thousand points
//! per path and markers per kind), so a long file makes a small drawing.
//!
//! Each panel's paths sit in a `<g>` that states its mapping (`data-scale-px-per-m`,
//! `data-centre-m`, `data-centre-px`), so the drawing's points can be read back in metres.

use std::fmt::Write as _;

use super::spatial::{escape, Views, PROJECTIONS};
use super::trajectory::{Markers, PathThinner};
use super::TIP_COLOUR;
use ancf_report::spatial_track::SpatialTrackSummary;

/// The drawing's title: the file, the counts, the largest pressure.
pub fn svg_title(s: &SpatialTrackSummary) -> String {
    let name = std::path::Path::new(&s.trajectory)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| s.trajectory.clone());
    let jumps = match s.branch_jumps {
        0 => String::new(),
        n => format!(", {}", crate::common::count(n, "branch jump")),
    };
    format!(
        "ancf track {name}: {}, spatial, payload {} kg, max P {:.0} kPa, {} not reached{jumps}",
        crate::common::count(s.points, "point"),
        s.payload_kg,
        s.max_pressure_kpa.unwrap_or(0.0),
        s.unreachable + s.failed
    )
}

/// What the spatial track drawing keeps as the points are tracked.
#[derive(Debug)]
pub struct SpatialSketch {
    targets: PathThinner<[f64; 3]>,
    reached: PathThinner<[f64; 3]>,
    unreachable: Markers<[f64; 3]>,
    jumps: Markers<[f64; 3]>,
    start: Option<[f64; 3]>,
}

impl SpatialSketch {
    /// A sketch of a trajectory with these targets (all of them, for the thinning step).
    pub fn new(targets: impl Iterator<Item = [f64; 3]> + Clone) -> Self {
        let lo = [0, 1, 2].map(|a| targets.clone().map(|p| p[a]).fold(f64::INFINITY, f64::min));
        let hi = [0, 1, 2].map(|a| {
            targets
                .clone()
                .map(|p| p[a])
                .fold(f64::NEG_INFINITY, f64::max)
        });
        let extent = (0..3).map(|a| hi[a] - lo[a]).fold(0.0, f64::max);
        let step = if extent.is_finite() {
            extent / 1000.0
        } else {
            0.0
        };
        SpatialSketch {
            targets: PathThinner::new(step),
            reached: PathThinner::new(step),
            unreachable: Markers::default(),
            jumps: Markers::default(),
            start: None,
        }
    }

    /// One more point: its target, the tip reached (`None`: not reached) and whether the
    /// arm reached it only by a branch jump.
    pub fn add(&mut self, target: [f64; 3], tip: Option<[f64; 3]>, branch_jump: bool) {
        self.start.get_or_insert(target);
        self.targets.push(Some(target));
        self.reached.push(tip);
        match tip {
            None => self.unreachable.push(target),
            Some(t) if branch_jump => self.jumps.push(t),
            Some(_) => {}
        }
    }

    /// The drawing.
    pub fn svg(self, title: &str) -> String {
        let targets: Vec<[f64; 3]> = self.targets.finish().into_iter().flatten().collect();
        let reached = self.reached.finish();
        // The reached path's runs (an unreachable point breaks it).
        let mut runs: Vec<Vec<[f64; 3]>> = vec![Vec::new()];
        for p in reached {
            match p {
                Some(p) => runs.last_mut().unwrap_or_else(|| unreachable!()).push(p),
                None => runs.push(Vec::new()),
            }
        }
        runs.retain(|r| !r.is_empty());
        let marks = &self.unreachable.points;
        let jumps = &self.jumps.points;
        let views = Views::fit(
            targets
                .iter()
                .chain(runs.iter().flatten())
                .chain(marks)
                .chain(jumps)
                .copied(),
        );
        let legend = if jumps.is_empty() {
            "dashed: targets; red: tip reached (inverse statics); rings: targets not reached; green: first target"
        } else {
            "dashed: targets; red: tip reached (inverse statics); rings: targets not reached; orange dots: branch jumps; green: first target"
        };
        let mut o = String::new();
        // Writing to a String cannot fail.
        let _ = (|| -> std::fmt::Result {
            views.open(&mut o, title)?;
            writeln!(
                o,
                r#"<text x="{}" y="34" font-family="sans-serif" font-size="11" text-anchor="middle">{}</text>"#,
                views.width() / 2.0,
                escape(legend)
            )?;
            for (k, &(h, v, name)) in PROJECTIONS.iter().enumerate() {
                views.frame(&mut o, k)?;
                let (cx, cy) = views.centre_px(k);
                writeln!(
                    o,
                    r#"<g data-view="{name}" data-scale-px-per-m="{}" data-centre-m="{},{}" data-centre-px="{cx},{cy}">"#,
                    views.scale, views.mid[h], views.mid[v]
                )?;
                if !targets.is_empty() {
                    writeln!(
                        o,
                        r#"<polyline class="targets" points="{}" fill="none" stroke="rgb(40,40,40)" stroke-width="1.2" stroke-dasharray="4 3"/>"#,
                        views.points_attr(k, &targets)
                    )?;
                }
                for run in &runs {
                    let (r, g, b) = (TIP_COLOUR.0, TIP_COLOUR.1, TIP_COLOUR.2);
                    if let [p] = run.as_slice() {
                        // A run of one point (between unreachable ones) as a dot.
                        let (a, c) = views.map(k, p);
                        writeln!(
                            o,
                            r#"<circle class="reached" cx="{a:.2}" cy="{c:.2}" r="2" fill="rgb({r},{g},{b})"/>"#
                        )?;
                    } else {
                        writeln!(
                            o,
                            r#"<polyline class="reached" points="{}" fill="none" stroke="rgb({r},{g},{b})" stroke-width="2"/>"#,
                            views.points_attr(k, run)
                        )?;
                    }
                }
                for m in marks {
                    let (a, b) = views.map(k, m);
                    writeln!(
                        o,
                        r#"<circle class="unreachable" cx="{a:.2}" cy="{b:.2}" r="4" fill="none" stroke="rgb(255,127,14)" stroke-width="1.5"/>"#
                    )?;
                }
                for m in jumps {
                    let (a, b) = views.map(k, m);
                    writeln!(
                        o,
                        r#"<circle class="branch-jump" cx="{a:.2}" cy="{b:.2}" r="4" fill="rgb(255,127,14)"/>"#
                    )?;
                }
                if let Some(s) = &self.start {
                    let (a, b) = views.map(k, s);
                    writeln!(
                        o,
                        r#"<circle class="start" cx="{a:.2}" cy="{b:.2}" r="3.5" fill="rgb(44,160,44)"/>"#
                    )?;
                }
                writeln!(o, "</g>")?;
            }
            writeln!(o, "</svg>")
        })();
        o
    }
}
