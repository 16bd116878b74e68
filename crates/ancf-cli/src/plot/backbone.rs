//! SVG drawing of one equilibrium (`ancf forward --svg`): the backbone along each element's
//! cubic, one colour per section, the nodes, the base, the payload and the tip.

use ancf_core::Robot;
use anyhow::{anyhow, Result};
use nalgebra::Vector4;
use plotters::prelude::*;

use super::{
    base_plate, display_size, draw_err, draw_legend, draw_offset, draw_plate, draw_unloaded, font,
    ipx, line_entry, metre_chart, px, sample_backbone, Bounds, Chart, S, SECTION_COLOURS,
    TIP_COLOUR,
};
use crate::common::trim;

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

/// Where everything goes, m, and the image size that suits it.
struct Layout {
    /// The backbone, one polyline per section.
    sections: Vec<Vec<(f64, f64)>>,
    plate: [(f64, f64); 2],
    unloaded: [(f64, f64); 2],
    first: Vector4<f64>,
    tip: Vector4<f64>,
    /// The payload: a cord and a box hanging below the tip.
    cord: f64,
    box_half: f64,
    payload_box: [(f64, f64); 2],
    /// Every point drawn (for the bounds and the legend's corner).
    all: Vec<(f64, f64)>,
    data: Bounds,
    width: u32,
    height: u32,
}

fn layout(plot: &BackbonePlot<'_>) -> Result<Layout> {
    let robot = plot.robot;
    let length = robot.length_m();
    let sections = sample_backbone(robot, plot.nodes);
    let (sa, ca) = robot.base().angle_rad.sin_cos();
    let no_nodes = || anyhow!("nothing to plot: no nodes");
    let first = *plot.nodes.first().ok_or_else(no_nodes)?;
    let last = *plot.nodes.last().ok_or_else(no_nodes)?;
    // The tip is the tip plate's far end (the last node without one).
    let tip = match robot.plate_m(plot.nodes, robot.sections().len() - 1) {
        Some([_, end]) => Vector4::new(end.x, end.y, last[2], last[3]),
        None => last,
    };
    let plate = base_plate(robot);
    let unloaded = [
        (first[0], first[1]),
        (first[0] + ca * length, first[1] + sa * length),
    ];
    let cord = 0.05 * length;
    let box_half = 0.035 * length;
    let payload_box = [
        (tip[0] - box_half, tip[1] - cord),
        (tip[0] + box_half, tip[1] - cord - 2.0 * box_half),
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
    Ok(Layout {
        sections,
        plate,
        unloaded,
        first,
        tip,
        cord,
        box_half,
        payload_box,
        all,
        data,
        width,
        height,
    })
}

/// The base: the rigid end plate (if any) and the clamped base plate with hatching.
fn draw_base<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, robot: &Robot<f64>, l: &Layout) -> Result<()> {
    let length = robot.length_m();
    let (sa, ca) = robot.base().angle_rad.sin_cos();
    draw_offset(chart, robot, (l.first[0], l.first[1]))?;
    let plate_half = 0.09 * length;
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
    draw_plate(chart, l.plate)
}

/// The backbone, one colour per section, and the nodes, coloured by the section they end
/// (the base node in black).
fn draw_backbone<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    plot: &BackbonePlot<'_>,
    l: &Layout,
) -> Result<()> {
    for (i, pts) in l.sections.iter().enumerate() {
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
    let mut node_colour = Vec::with_capacity(plot.nodes.len());
    node_colour.push(BLACK);
    for (i, s) in plot.robot.sections().iter().enumerate() {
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
    Ok(())
}

/// The payload hanging from the tip: a cord, a box and its mass.
fn draw_payload<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, l: &Layout, payload_kg: f64) -> Result<()> {
    let (tip_x, tip_y) = (l.tip[0], l.tip[1]);
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(tip_x, tip_y), (tip_x, tip_y - l.cord)],
            BLACK.stroke_width(px(1)),
        )))
        .map_err(draw_err)?;
    chart
        .draw_series(std::iter::once(Rectangle::new(
            l.payload_box,
            RGBColor(90, 90, 90).filled(),
        )))
        .map_err(draw_err)?;
    chart
        .draw_series(std::iter::once(
            EmptyElement::at((tip_x + l.box_half, tip_y - l.cord - l.box_half))
                + Text::new(
                    format!("payload {} g", trim(payload_kg * 1e3, 3)),
                    (ipx(8), -ipx(7)),
                    font(15),
                ),
        ))
        .map_err(draw_err)?;
    Ok(())
}

/// The tip: a marker, its direction, and its coordinates (on the side with more room).
fn draw_tip<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    l: &Layout,
    r: &Bounds,
    length: f64,
) -> Result<()> {
    let (tip_x, tip_y) = (l.tip[0], l.tip[1]);
    let arrow = 0.06 * length;
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![
                (tip_x, tip_y),
                (tip_x + l.tip[2] * arrow, tip_y + l.tip[3] * arrow),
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
    Ok(())
}

/// Renders the backbone as an SVG document.
pub fn backbone_svg(plot: &BackbonePlot<'_>) -> Result<String> {
    let length = plot.robot.length_m();
    let l = layout(plot)?;
    let (margin, x_labels, y_labels) = (px(16), px(50), px(70));
    let mut svg = String::new();
    {
        let root =
            SVGBackend::with_string(&mut svg, (l.width * S, l.height * S)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let area = root.titled(plot.title, font(20)).map_err(draw_err)?;
        let (aw, ah) = area.dim_in_pixel();
        let pw = aw.saturating_sub(2 * margin + y_labels).max(10) as f64;
        let ph = ah.saturating_sub(2 * margin + x_labels).max(10) as f64;
        let r = l.data.equal_aspect(0.08 * length, pw, ph);
        let mut chart = metre_chart(&area, margin, None, &r)?;
        draw_unloaded(&mut chart, l.unloaded)?;
        draw_base(&mut chart, plot.robot, &l)?;
        draw_backbone(&mut chart, plot, &l)?;
        if plot.payload_kg > 0.0 {
            draw_payload(&mut chart, &l, plot.payload_kg)?;
        }
        draw_tip(&mut chart, &l, &r, length)?;
        draw_legend(&mut chart, legend_corner(&l.all, &r), 12, 14)?;
        root.present().map_err(draw_err)?;
    }
    Ok(display_size(svg, l.width, l.height))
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
