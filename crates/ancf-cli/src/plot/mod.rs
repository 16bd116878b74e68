//! SVG drawings for a person to look at: [`backbone`] (`ancf forward --svg`), [`trajectory`]
//! (`ancf track --svg`), [`spatial`] and [`spatial_track`] (the same two for spatial
//! robots) and [`workspace`] (`ancf workspace --svg`), and the helpers they share (here).
//!
//! Drawn with plotters' SVG backend only: text becomes `<text>` elements rendered by the
//! viewer, so no font crate is compiled in (plotters' built-in "naive" font only estimates
//! label sizes for the layout). The axes have the same scale, so curvature looks as it is.

use ancf_core::Robot;
use anyhow::{anyhow, Result};
use nalgebra::Vector4;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

pub mod backbone;
pub mod calibration;
pub mod spatial;
pub mod spatial_track;
pub mod trajectory;
pub mod workspace;

/// A chart with both axes in metres, on the SVG backend.
pub(crate) type Chart<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Points per element along the drawn curve (the curve is the element's cubic, not a polyline
/// through the nodes).
const SAMPLES_PER_ELEMENT: usize = 16;

/// Section colours (matplotlib's "tab10"), cycled.
pub(crate) const SECTION_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];
pub(crate) const TIP_COLOUR: RGBColor = RGBColor(214, 39, 40);
pub(crate) const GREY: RGBColor = RGBColor(150, 150, 150);

/// The backbone sampled along each element's cubic, one polyline per section, m, each
/// ending with its section's end plate (when it has one).
///
/// Nodes beyond those the robot has are ignored; missing ones end the curve early.
pub fn sample_backbone(robot: &Robot<f64>, nodes: &[Vector4<f64>]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::with_capacity(robot.sections().len());
    let mut k = 0;
    for (i, s) in robot.sections().iter().enumerate() {
        let mut pts = Vec::with_capacity(s.elements * SAMPLES_PER_ELEMENT + 2);
        for _ in 0..s.elements {
            // A section after a plate starts at the plate's far end.
            let (Some(qa), Some(qb)) = (robot.element_start_node(nodes, k), nodes.get(k + 1))
            else {
                break;
            };
            let first = if pts.is_empty() { 0 } else { 1 };
            for j in first..=SAMPLES_PER_ELEMENT {
                let p = s.backbone_point_m(&qa, qb, j as f64 / SAMPLES_PER_ELEMENT as f64);
                pts.push((p.x, p.y));
            }
            k += 1;
        }
        // The section's end plate: the straight last stretch of its polyline.
        if s.plate_length_m > 0.0
            && k == robot.sections()[..=i]
                .iter()
                .map(|s| s.elements)
                .sum::<usize>()
        {
            if let Some([_, end]) = robot.plate_m(nodes, i) {
                pts.push((end.x, end.y));
            }
        }
        out.push(pts);
    }
    out
}

/// Axis-aligned bounds of a set of points.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Bounds {
    pub(crate) x0: f64,
    pub(crate) x1: f64,
    pub(crate) y0: f64,
    pub(crate) y1: f64,
}

impl Bounds {
    pub(crate) fn of(points: impl IntoIterator<Item = (f64, f64)>) -> Self {
        let mut b = Bounds {
            x0: f64::INFINITY,
            x1: f64::NEG_INFINITY,
            y0: f64::INFINITY,
            y1: f64::NEG_INFINITY,
        };
        for (x, y) in points {
            if x.is_finite() && y.is_finite() {
                b.x0 = b.x0.min(x);
                b.x1 = b.x1.max(x);
                b.y0 = b.y0.min(y);
                b.y1 = b.y1.max(y);
            }
        }
        b
    }

    /// Grown by `pad` on every side, then widened in x or y so that `w × h` pixels show both
    /// axes at one scale.
    pub(crate) fn equal_aspect(self, pad: f64, w: f64, h: f64) -> Self {
        let (cx, cy) = ((self.x0 + self.x1) / 2.0, (self.y0 + self.y1) / 2.0);
        let dx = self.x1 - self.x0 + 2.0 * pad;
        let dy = self.y1 - self.y0 + 2.0 * pad;
        let scale = (dx / w).max(dy / h);
        let (hx, hy) = (scale * w / 2.0, scale * h / 2.0);
        Bounds {
            x0: cx - hx,
            x1: cx + hx,
            y0: cy - hy,
            y1: cy + hy,
        }
    }
}

/// Supersampling: plotters snaps every coordinate to an integer pixel, which makes a smooth
/// curve visibly jagged. Drawing on an `S`-times larger canvas and declaring the display size
/// in the `<svg>` header (the `viewBox` keeps the drawing units) gives `1/S`-pixel precision.
pub(crate) const S: u32 = 4;

/// A length in display pixels, in canvas units.
pub(crate) fn px(v: u32) -> u32 {
    v * S
}

/// A signed offset in display pixels, in canvas units.
pub(crate) fn ipx(v: i32) -> i32 {
    v * S as i32
}

/// A sans-serif font of `size` display pixels.
pub(crate) fn font(size: u32) -> TextStyle<'static> {
    ("sans-serif", f64::from(px(size))).into_font().into()
}

/// Rewrites the `width`/`height` of plotters' `<svg>` header to the display size.
pub(crate) fn display_size(svg: String, width: u32, height: u32) -> String {
    let canvas = format!(r#"<svg width="{}" height="{}" "#, width * S, height * S);
    let display = format!(r#"<svg width="{width}" height="{height}" "#);
    if svg.starts_with(&canvas) {
        svg.replacen(&canvas, &display, 1)
    } else {
        svg
    }
}

/// A chart on `area` showing `r` (equal scales), with the labels of [`draw_metre_axes`]:
/// the frame of every plot.
pub(crate) fn metre_chart<'a, 'b>(
    area: &'a DrawingArea<SVGBackend<'b>, Shift>,
    margin: u32,
    caption: Option<&str>,
    r: &Bounds,
) -> Result<Chart<'a, 'b>> {
    let mut builder = ChartBuilder::on(area);
    builder.margin(margin);
    if let Some(c) = caption {
        builder.caption(c, font(15));
    }
    let mut chart = builder
        .x_label_area_size(px(50))
        .y_label_area_size(px(70))
        .build_cartesian_2d(r.x0..r.x1, r.y0..r.y1)
        .map_err(draw_err)?;
    draw_metre_axes(&mut chart, r)?;
    Ok(chart)
}

/// The axes and grid of every plot: x and y in metres, tick labels with enough decimals to
/// tell the ticks of `r` apart, light grid lines.
pub(crate) fn draw_metre_axes<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, r: &Bounds) -> Result<()> {
    let (xd, yd) = (tick_decimals(r.x1 - r.x0), tick_decimals(r.y1 - r.y0));
    let x_ticks = move |v: &f64| tick(*v, xd);
    let y_ticks = move |v: &f64| tick(*v, yd);
    chart
        .configure_mesh()
        .x_desc("x [m]")
        .y_desc("y [m]")
        .x_label_formatter(&x_ticks)
        .y_label_formatter(&y_ticks)
        .label_style(font(13))
        .axis_desc_style(font(15))
        .set_all_tick_mark_size(px(5))
        .axis_style(BLACK.stroke_width(px(1)))
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(px(1)))
        .light_line_style(RGBColor(242, 242, 242).stroke_width(px(1)))
        .draw()
        .map_err(draw_err)
}

/// Decimals that tell ticks of a span apart (plotters puts about ten on an axis).
fn tick_decimals(span: f64) -> usize {
    let step = span / 10.0;
    if step.is_finite() && step > 0.0 {
        (-step.log10()).ceil().clamp(0.0, 9.0) as usize
    } else {
        2
    }
}

/// A tick label, without the "-0.00" that rounding a tiny negative value gives.
fn tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// A plotters error as the one-line error of the command.
pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("cannot draw the SVG: {e}")
}

/// A legend entry: a short line of `colour`, `w` display pixels wide.
pub(crate) fn line_entry(
    colour: RGBColor,
    w: u32,
) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y): (i32, i32)| {
        PathElement::new(vec![(x, y), (x + ipx(20), y)], colour.stroke_width(px(w)))
    }
}

/// The clamped base plate: across the base direction through the mount point (origin),
/// 0.09 L to each side.
pub(crate) fn base_plate(robot: &Robot<f64>) -> [(f64, f64); 2] {
    let (sa, ca) = robot.base().angle_rad.sin_cos();
    let half = 0.09 * robot.length_m();
    [(-sa * half, ca * half), (sa * half, -ca * half)]
}

/// The unloaded straight robot, dashed, as the reference of the shapes (labelled).
pub(crate) fn draw_unloaded<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    unloaded: [(f64, f64); 2],
) -> Result<()> {
    chart
        .draw_series(std::iter::once(DashedPathElement::new(
            unloaded,
            ipx(6),
            ipx(4),
            GREY.stroke_width(px(1)),
        )))
        .map_err(draw_err)?
        .label("unloaded (straight)")
        .legend(line_entry(GREY, 1));
    Ok(())
}

/// The base plate as a thick line (labelled).
pub(crate) fn draw_plate<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    plate: [(f64, f64); 2],
) -> Result<()> {
    chart
        .draw_series(std::iter::once(PathElement::new(
            plate.to_vec(),
            BLACK.stroke_width(px(5)),
        )))
        .map_err(draw_err)?
        .label("base plate")
        .legend(line_entry(BLACK, 5));
    Ok(())
}

/// The rigid end plate between the mount point and the first node, when the base has an
/// offset.
pub(crate) fn draw_offset<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    robot: &Robot<f64>,
    first: (f64, f64),
) -> Result<()> {
    if robot.base().offset_m > 0.0 {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0), first],
                BLACK.mix(0.6).stroke_width(px(6)),
            )))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// The legend of the labelled series, at `position`.
pub(crate) fn draw_legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
    margin: u32,
    font_size: u32,
) -> Result<()> {
    chart
        .configure_series_labels()
        .position(position)
        .margin(px(margin))
        .legend_area_size(px(30))
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(200, 200, 200).stroke_width(px(1)))
        .label_font(font(font_size))
        .draw()
        .map_err(draw_err)
}
