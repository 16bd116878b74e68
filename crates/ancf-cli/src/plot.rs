//! SVG drawings of a backbone, for a person to look at.
//!
//! Drawn with plotters' SVG backend only: text becomes `<text>` elements rendered by the
//! viewer, so no font crate is compiled in (plotters' built-in "naive" font only estimates
//! label sizes for the layout). The axes have the same scale, so curvature looks as it is.

use ancf_core::Robot;
use anyhow::{anyhow, Result};
use nalgebra::Vector4;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

pub mod trajectory;

/// Points per element along the drawn curve (the curve is the element's cubic, not a polyline
/// through the nodes).
const SAMPLES_PER_ELEMENT: usize = 16;

/// Section colours (matplotlib's "tab10"), cycled.
const SECTION_COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];
const TIP_COLOUR: RGBColor = RGBColor(214, 39, 40);
const GREY: RGBColor = RGBColor(150, 150, 150);

/// What to draw.
#[derive(Clone, Copy, Debug)]
pub struct BackbonePlot<'a> {
    /// The robot (element lengths, base, sections).
    pub robot: &'a Robot<f64>,
    /// Node coordinates `[x, y, x', y']`, base first, as solved for `robot`.
    pub nodes: &'a [Vector4<f64>],
    /// Payload at the tip, kg (drawn as a box when positive).
    pub payload_kg: f64,
    /// Title line (what was applied).
    pub title: &'a str,
}

/// The backbone sampled along each element's cubic, one polyline per section, m.
///
/// Nodes beyond those the robot has are ignored; missing ones end the curve early.
pub fn sample_backbone(robot: &Robot<f64>, nodes: &[Vector4<f64>]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::with_capacity(robot.sections().len());
    let mut k = 0;
    for s in robot.sections() {
        let mut pts = Vec::with_capacity(s.elements * SAMPLES_PER_ELEMENT + 1);
        for _ in 0..s.elements {
            let (Some(qa), Some(qb)) = (nodes.get(k), nodes.get(k + 1)) else {
                break;
            };
            let first = if pts.is_empty() { 0 } else { 1 };
            for j in first..=SAMPLES_PER_ELEMENT {
                let p = s.backbone_point_m(qa, qb, j as f64 / SAMPLES_PER_ELEMENT as f64);
                pts.push((p.x, p.y));
            }
            k += 1;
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

/// Renders the backbone as an SVG document.
pub fn backbone_svg(plot: &BackbonePlot<'_>) -> Result<String> {
    let robot = plot.robot;
    let length = robot.length_m();
    let sections = sample_backbone(robot, plot.nodes);
    let base = robot.base();
    let (sa, ca) = base.angle_rad.sin_cos();
    let first = plot
        .nodes
        .first()
        .ok_or_else(|| anyhow!("nothing to plot: no nodes"))?;
    let tip = plot
        .nodes
        .last()
        .ok_or_else(|| anyhow!("nothing to plot: no nodes"))?;
    let (tip_x, tip_y) = (tip[0], tip[1]);

    // The base plate: perpendicular to the base direction through the mount point (origin).
    let plate_half = 0.09 * length;
    let plate = [
        (-sa * plate_half, ca * plate_half),
        (sa * plate_half, -ca * plate_half),
    ];
    // The straight, unloaded backbone for reference.
    let unloaded = [
        (first[0], first[1]),
        (first[0] + ca * length, first[1] + sa * length),
    ];
    // The payload: a cord and a box hanging below the tip.
    let cord = 0.05 * length;
    let box_half = 0.035 * length;
    let payload_box = [
        (tip_x - box_half, tip_y - cord),
        (tip_x + box_half, tip_y - cord - 2.0 * box_half),
    ];

    let mut all: Vec<(f64, f64)> = sections.iter().flatten().copied().collect();
    all.extend(plate);
    all.extend(unloaded);
    all.push((0.0, 0.0));
    if plot.payload_kg > 0.0 {
        all.extend(payload_box);
    }
    let data = Bounds::of(all.iter().copied());
    if !data.x0.is_finite() {
        return Err(anyhow!("nothing to plot: no finite coordinates"));
    }

    // Image proportions follow the data (within limits); equal_aspect fixes the rest.
    let (dw, dh) = (
        data.x1 - data.x0 + 0.2 * length,
        data.y1 - data.y0 + 0.2 * length,
    );
    let (width, height) = if dw >= dh {
        (900u32, ((900.0 * dh / dw) as u32 + 90).clamp(560, 900))
    } else {
        (((900.0 * dw / dh) as u32 + 80).clamp(620, 900), 900u32)
    };

    let margin = px(16);
    let x_labels = px(50);
    let y_labels = px(70);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width * S, height * S)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let area = root.titled(plot.title, font(20)).map_err(draw_err)?;
        let (aw, ah) = area.dim_in_pixel();
        let pw = aw.saturating_sub(2 * margin + y_labels).max(10) as f64;
        let ph = ah.saturating_sub(2 * margin + x_labels).max(10) as f64;
        let r = data.equal_aspect(0.08 * length, pw, ph);
        let mut chart = ChartBuilder::on(&area)
            .margin(margin)
            .x_label_area_size(x_labels)
            .y_label_area_size(y_labels)
            .build_cartesian_2d(r.x0..r.x1, r.y0..r.y1)
            .map_err(draw_err)?;
        draw_metre_axes(&mut chart, &r)?;

        // Legend entries: a short line or a marker, at the scaled size.
        let line_entry = |colour: RGBColor, w: u32| {
            move |(x, y): (i32, i32)| {
                PathElement::new(vec![(x, y), (x + ipx(20), y)], colour.stroke_width(px(w)))
            }
        };

        // Reference: the unloaded straight robot.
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

        // The base: rigid end plate (if any) and the clamped base plate with hatching.
        if base.offset_m > 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, 0.0), (first[0], first[1])],
                    BLACK.mix(0.6).stroke_width(px(6)),
                )))
                .map_err(draw_err)?;
        }
        let hatch = 0.03 * length;
        let hatches = (0..=6).map(|i| {
            let t = -1.0 + i as f64 / 3.0;
            let (x, y) = (-sa * plate_half * t, ca * plate_half * t);
            // Behind the plate (away from the robot), slanted.
            let (bx, by) = (
                -ca * hatch - sa * hatch * 0.6,
                -sa * hatch + ca * hatch * 0.6,
            );
            PathElement::new(vec![(x, y), (x + bx, y + by)], BLACK.stroke_width(px(1)))
        });
        chart.draw_series(hatches).map_err(draw_err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                plate.to_vec(),
                BLACK.stroke_width(px(5)),
            )))
            .map_err(draw_err)?
            .label("base plate")
            .legend(line_entry(BLACK, 5));

        // The backbone, one colour per section.
        for (i, pts) in sections.iter().enumerate() {
            let colour = SECTION_COLOURS[i % SECTION_COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    colour.stroke_width(px(3)),
                ))
                .map_err(draw_err)?
                .label(format!("section {}", i + 1))
                .legend(line_entry(colour, 3));
        }

        // Nodes, coloured by the section they end (the base node in black).
        let mut node_colour = Vec::with_capacity(plot.nodes.len());
        node_colour.push(BLACK);
        for (i, s) in robot.sections().iter().enumerate() {
            node_colour.extend(std::iter::repeat_n(
                SECTION_COLOURS[i % SECTION_COLOURS.len()],
                s.elements,
            ));
        }
        chart
            .draw_series(plot.nodes.iter().zip(&node_colour).map(|(q, c)| {
                EmptyElement::at((q[0], q[1]))
                    + Circle::new((0, 0), px(4), WHITE.filled())
                    + Circle::new((0, 0), px(4), c.stroke_width(px(2)))
            }))
            .map_err(draw_err)?
            .label("nodes")
            .legend(|(x, y)| {
                EmptyElement::at((x + ipx(10), y))
                    + Circle::new((0, 0), px(4), BLACK.stroke_width(px(2)))
            });

        // The payload hanging from the tip.
        if plot.payload_kg > 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(tip_x, tip_y), (tip_x, tip_y - cord)],
                    BLACK.stroke_width(px(1)),
                )))
                .map_err(draw_err)?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    payload_box,
                    RGBColor(90, 90, 90).filled(),
                )))
                .map_err(draw_err)?;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((tip_x + box_half, tip_y - cord - box_half))
                        + Text::new(
                            format!("payload {} g", trim_number(plot.payload_kg * 1e3)),
                            (ipx(8), -ipx(7)),
                            font(15),
                        ),
                ))
                .map_err(draw_err)?;
        }

        // The tip: a marker, its direction, and its coordinates.
        let arrow = 0.06 * length;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (tip_x, tip_y),
                    (tip_x + tip[2] * arrow, tip_y + tip[3] * arrow),
                ],
                TIP_COLOUR.stroke_width(px(2)),
            )))
            .map_err(draw_err)?;
        let label = format!("tip ({:.1}, {:.1}) mm", tip_x * 1e3, tip_y * 1e3);
        let label_dx = if tip_x >= (r.x0 + r.x1) / 2.0 {
            -ipx(label.len() as i32 * 8 + 10)
        } else {
            ipx(12)
        };
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((tip_x, tip_y))
                    + Circle::new((0, 0), px(6), TIP_COLOUR.filled())
                    + Text::new(label, (label_dx, -ipx(20)), font(15)),
            ))
            .map_err(draw_err)?
            .label("tip")
            .legend(|(x, y)| {
                EmptyElement::at((x + ipx(10), y)) + Circle::new((0, 0), px(5), TIP_COLOUR.filled())
            });

        chart
            .configure_series_labels()
            .position(legend_corner(&all, &r))
            .margin(px(12))
            .legend_area_size(px(30))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(200, 200, 200).stroke_width(px(1)))
            .label_font(font(14))
            .draw()
            .map_err(draw_err)?;
        root.present().map_err(draw_err)?;
    }
    Ok(display_size(svg, width, height))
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
fn ipx(v: i32) -> i32 {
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

/// The axes and grid of every plot: x and y in metres, tick labels with enough decimals to
/// tell the ticks of `r` apart, light grid lines.
pub(crate) fn draw_metre_axes<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    r: &Bounds,
) -> Result<()> {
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

/// `30`, `-90`, `12.5`: a number without trailing zeros (at most 3 decimals; never `-0`).
pub(crate) fn trim_number(v: f64) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// The corner of the plot farthest from everything drawn, for the legend.
fn legend_corner(points: &[(f64, f64)], r: &Bounds) -> SeriesLabelPosition {
    let corners = [
        (r.x1, r.y1, SeriesLabelPosition::UpperRight),
        (r.x0, r.y1, SeriesLabelPosition::UpperLeft),
        (r.x1, r.y0, SeriesLabelPosition::LowerRight),
        (r.x0, r.y0, SeriesLabelPosition::LowerLeft),
    ];
    let clearance = |cx: f64, cy: f64| {
        points
            .iter()
            .map(|(x, y)| (x - cx).abs().max((y - cy).abs()))
            .fold(f64::INFINITY, f64::min)
    };
    let mut best = (f64::NEG_INFINITY, SeriesLabelPosition::UpperRight);
    for (cx, cy, pos) in corners {
        let c = clearance(cx, cy);
        if c > best.0 {
            best = (c, pos);
        }
    }
    best.1
}

/// A plotters error as the one-line error of the command.
pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("cannot draw the SVG: {e}")
}
