//! SVG drawing of a workspace analysis (`ancf workspace --svg`), in the manner of the
//! paper's Fig. 9: per payload the sample cloud, the boundary polygon and the unactuated
//! shape, on equal axes in metres.

use ancf_report::forward::{Actuation, ForwardRequest};
use ancf_report::workspace::{PayloadWorkspace, WorkspaceOut};
use ancf_report::{Model, Names};
use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::{display_size, draw_err, font, metre_chart, px, sample_backbone, Bounds, Chart, S};
use crate::common::trim;

/// At most this many sample points per payload are drawn (every k-th reached sample):
/// enough to show the cloud's density, small enough for a browser.
pub const SVG_POINTS_PER_PAYLOAD: usize = 3000;

/// Payload colours (matplotlib's "tab10" blue, orange, green, red, purple…), cycled.
const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn colour(k: usize) -> RGBColor {
    COLOURS[k % COLOURS.len()]
}

/// The unactuated backbone under a payload, one polyline per section, m (empty if that solve
/// fails).
fn unactuated(model: &std::sync::Arc<Model>, payload_kg: f64) -> Vec<Vec<(f64, f64)>> {
    let zeros = [0.0; ancf_core::MAX_SECTIONS];
    let actuation = Actuation::TorquesNm(&zeros[..model.sections()]);
    let req = ForwardRequest::new(actuation, Names::Flags).with_payload_kg(payload_kg);
    match model.forward(&req) {
        Ok(f) => sample_backbone(model.robot(), f.solution.config.nodes()),
        Err(_) => Vec::new(),
    }
}

/// Per payload what is drawn: the kept sample tips, the boundary, the unactuated shape.
struct Layer<'a> {
    result: &'a PayloadWorkspace,
    points: &'a [[f64; 2]],
    unactuated: Vec<Vec<(f64, f64)>>,
}

/// Clouds first, in reverse so that the reference cloud (usually the largest) is at the
/// back; then per payload the boundary, the unactuated shape and its tip.
fn draw_layers<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, layers: &[Layer<'_>]) -> Result<()> {
    for (k, l) in layers.iter().enumerate().rev() {
        let c = colour(k);
        chart
            .draw_series(
                l.points
                    .iter()
                    .map(|p| Circle::new((p[0], p[1]), px(1), c.mix(0.35).filled())),
            )
            .map_err(draw_err)?;
    }
    for (k, l) in layers.iter().enumerate() {
        let c = colour(k);
        let b = &l.result.workspace.area.boundary_m;
        if !b.is_empty() {
            let mut closed: Vec<(f64, f64)> = b.iter().map(|p| (p[0], p[1])).collect();
            closed.push(closed[0]);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    closed,
                    c.stroke_width(px(2)),
                )))
                .map_err(draw_err)?;
        }
        for section in &l.unactuated {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    section.clone(),
                    c.mix(0.9).stroke_width(px(4)),
                )))
                .map_err(draw_err)?;
        }
        if let Some(tip) = l.unactuated.last().and_then(|s| s.last()) {
            chart
                .draw_series(std::iter::once(Circle::new(*tip, px(5), c.filled())))
                .map_err(draw_err)?;
        }
    }
    Ok(())
}

/// The legend: one row per payload, `legend_h` pixels each, from `x`.
fn draw_payload_legend(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    layers: &[Layer<'_>],
    x: i32,
    legend_h: u32,
) -> Result<()> {
    for (k, l) in layers.iter().enumerate() {
        let r = l.result;
        let w = &r.workspace;
        let y = (k as u32 * legend_h + legend_h / 2) as i32;
        let text = format!(
            "{} g: area {:.1} cm²{}; {} samples, {} failed; cloud, boundary, unactuated shape",
            trim(w.payload_kg * 1e3, 3),
            w.area.area_m2 * 1e4,
            if k == 0 {
                String::new()
            } else {
                format!(" ({:+.1} %)", -r.reduction_pct)
            },
            w.stats.samples,
            w.stats.failed
        );
        area.draw(&PathElement::new(
            vec![(x, y), (x + px(30) as i32, y)],
            colour(k).stroke_width(px(4)),
        ))
        .map_err(draw_err)?;
        area.draw(&Text::new(
            text,
            (x + px(40) as i32, y - px(8) as i32),
            font(14),
        ))
        .map_err(draw_err)?;
    }
    Ok(())
}

/// The paper's Fig. 9 for our model; `points[k]` are the sample tips kept for payload `k`.
pub fn workspace_svg(out: &WorkspaceOut, points: &[Vec<[f64; 2]>]) -> Result<String> {
    let info = &out.info;
    let robot = info.model.robot();
    let length = robot.length_m();
    let layers: Vec<Layer<'_>> = out
        .results
        .iter()
        .zip(points)
        .map(|(result, points)| Layer {
            result,
            points,
            unactuated: unactuated(&info.model, result.workspace.payload_kg),
        })
        .collect();
    let mut all: Vec<(f64, f64)> = vec![(0.0, 0.0)];
    for l in &layers {
        all.extend(
            l.result
                .workspace
                .area
                .boundary_m
                .iter()
                .map(|p| (p[0], p[1])),
        );
        all.extend(l.points.iter().map(|p| (p[0], p[1])));
        all.extend(l.unactuated.iter().flatten().copied());
    }
    let (width, height) = (900u32, 900u32);
    let (margin, x_labels, y_labels, legend_h) = (px(16), px(50), px(70), px(26));
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width * S, height * S)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let title = format!(
            "ancf workspace: base {}°, {} samples per payload (seed {})",
            trim(info.model.base_angle_deg(), 3),
            info.monte_carlo.samples,
            info.monte_carlo.seed
        );
        let area = root.titled(&title, font(20)).map_err(draw_err)?;
        let (aw, ah) = area.dim_in_pixel();
        let legend_rows = layers.len() as u32;
        let pw = f64::from(aw.saturating_sub(2 * margin + y_labels).max(10));
        let ph = f64::from(
            ah.saturating_sub(2 * margin + x_labels + legend_rows * legend_h)
                .max(10),
        );
        let r = Bounds::of(all.iter().copied()).equal_aspect(0.08 * length, pw, ph);
        let (plot_area, legend_area) =
            area.split_vertically(ah.saturating_sub(legend_rows * legend_h + margin));
        let mut chart = metre_chart(&plot_area, margin, None, &r)?;
        draw_layers(&mut chart, &layers)?;
        // The base plate at the origin, across the base direction.
        let (sa, ca) = robot.base().angle_rad.sin_cos();
        let half = 0.08 * length;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(-sa * half, ca * half), (sa * half, -ca * half)],
                BLACK.stroke_width(px(5)),
            )))
            .map_err(draw_err)?;
        draw_payload_legend(&legend_area, &layers, (margin + y_labels) as i32, legend_h)?;
        root.present().map_err(draw_err)?;
    }
    Ok(display_size(svg, width, height))
}
