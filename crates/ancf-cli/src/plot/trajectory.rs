//! SVG drawing of a tracked trajectory (`ancf track --svg`): on the left the whole robot with
//! a few backbone shapes along the trajectory, on the right a close-up of the targets and the
//! tip path the model predicts for the computed pressures. Same style as the backbone plot:
//! equal axes in metres, supersampled, a legend in the emptiest corner.

use anyhow::{anyhow, Result};
use nalgebra::Vector4;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::{
    display_size, draw_err, draw_metre_axes, font, ipx, px, sample_backbone, Bounds, GREY, S,
    SECTION_COLOURS, TIP_COLOUR,
};

const TARGET_COLOUR: RGBColor = RGBColor(40, 40, 40);
const START_COLOUR: RGBColor = RGBColor(44, 160, 44);
const JUMP_COLOUR: RGBColor = RGBColor(255, 127, 14);
const PREDICTED_LABEL: &str = "predicted tip (forward model, warm-started)";

fn section_label(section: usize, shapes: usize) -> String {
    format!("section {section} (shapes 1–{shapes})")
}

/// The corner for a legend of `labels`: the one whose (estimated) legend box covers the
/// fewest drawn points, then the one farthest from them. `pw` is the plot width in display
/// pixels.
fn legend_spot(
    points: &[(f64, f64)],
    r: &Bounds,
    pw: f64,
    labels: &[String],
) -> SeriesLabelPosition {
    let scale = (r.x1 - r.x0) / pw.max(1.0);
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0) as f64;
    // plotters' entry: a 30 px sample, the label (about 7 px a character at 13 px), margins.
    let (w, h) = (
        (60.0 + 7.0 * chars) * scale,
        (24.0 + 20.0 * labels.len() as f64) * scale,
    );
    let corners = [
        (
            r.x1 - w,
            r.x1,
            r.y1 - h,
            r.y1,
            SeriesLabelPosition::UpperRight,
        ),
        (
            r.x0,
            r.x0 + w,
            r.y1 - h,
            r.y1,
            SeriesLabelPosition::UpperLeft,
        ),
        (
            r.x1 - w,
            r.x1,
            r.y0,
            r.y0 + h,
            SeriesLabelPosition::LowerRight,
        ),
        (
            r.x0,
            r.x0 + w,
            r.y0,
            r.y0 + h,
            SeriesLabelPosition::LowerLeft,
        ),
    ];
    let mut best: Option<(usize, f64, SeriesLabelPosition)> = None;
    for (x0, x1, y0, y1, pos) in corners {
        let covered = points
            .iter()
            .filter(|(x, y)| (x0..=x1).contains(x) && (y0..=y1).contains(y))
            .count();
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        let clearance = points
            .iter()
            .map(|(x, y)| (x - cx).abs().max((y - cy).abs()))
            .fold(f64::INFINITY, f64::min);
        if best
            .as_ref()
            .is_none_or(|(c, cl, _)| covered < *c || (covered == *c && clearance > *cl))
        {
            best = Some((covered, clearance, pos));
        }
    }
    best.map_or(SeriesLabelPosition::UpperRight, |b| b.2)
}

/// What to draw.
#[derive(Clone, Copy, Debug)]
pub struct TrajectoryPlot<'a> {
    /// The robot (as solved: its base angle applies).
    pub robot: &'a ancf_core::Robot<f64>,
    /// Target tip positions, m, in order.
    pub targets: &'a [(f64, f64)],
    /// Predicted tip position per target, m (`None` where nothing was solved).
    pub predicted: &'a [Option<(f64, f64)>],
    /// Targets that could not be reached, m.
    pub unreachable: &'a [(f64, f64)],
    /// Targets reached only by a branch jump, m.
    pub branch_jumps: &'a [(f64, f64)],
    /// A few backbone shapes (node coordinates `[x, y, x', y']`, base first), in order.
    pub shapes: &'a [Vec<Vector4<f64>>],
    /// Title line.
    pub title: &'a str,
}

/// The parts of a polyline inside `r` (segment by segment, Liang–Barsky): plotters does not
/// clip to the plotting area.
fn clip(points: &[(f64, f64)], r: &Bounds) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for w in points.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        let (dx, dy) = (x1 - x0, y1 - y0);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut inside = true;
        for (p, q) in [
            (-dx, x0 - r.x0),
            (dx, r.x1 - x0),
            (-dy, y0 - r.y0),
            (dy, r.y1 - y0),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    inside = false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !inside || t0 > t1 {
            if current.len() > 1 {
                out.push(std::mem::take(&mut current));
            }
            current.clear();
            continue;
        }
        let a = (x0 + t0 * dx, y0 + t0 * dy);
        let b = (x0 + t1 * dx, y0 + t1 * dy);
        if current.is_empty() || t0 > 0.0 {
            if current.len() > 1 {
                out.push(std::mem::take(&mut current));
            }
            current.clear();
            current.push(a);
        }
        current.push(b);
        if t1 < 1.0 {
            out.push(std::mem::take(&mut current));
        }
    }
    if current.len() > 1 {
        out.push(current);
    }
    out
}

/// Runs of consecutive solved points.
fn runs(points: &[Option<(f64, f64)>]) -> Vec<Vec<(f64, f64)>> {
    let mut out = vec![Vec::new()];
    for p in points {
        match p {
            Some(p) => out.last_mut().map(|r| r.push(*p)).unwrap_or(()),
            None => out.push(Vec::new()),
        }
    }
    out.retain(|r| !r.is_empty());
    out
}

/// Renders the drawing as an SVG document.
pub fn trajectory_svg(plot: &TrajectoryPlot<'_>) -> Result<String> {
    let robot = plot.robot;
    let length = robot.length_m();
    if plot.targets.is_empty() {
        return Err(anyhow!("nothing to plot: no targets"));
    }
    let base = robot.base();
    let (sa, ca) = base.angle_rad.sin_cos();
    let first = (base.offset_m * ca, base.offset_m * sa);
    let plate_half = 0.09 * length;
    let plate = [
        (-sa * plate_half, ca * plate_half),
        (sa * plate_half, -ca * plate_half),
    ];
    let unloaded = [first, (first.0 + ca * length, first.1 + sa * length)];
    let shapes: Vec<Vec<Vec<(f64, f64)>>> = plot
        .shapes
        .iter()
        .map(|nodes| sample_backbone(robot, nodes))
        .collect();
    let predicted = runs(plot.predicted);
    let path_points: Vec<(f64, f64)> = plot
        .targets
        .iter()
        .copied()
        .chain(predicted.iter().flatten().copied())
        .collect();

    let (width, height) = (1400u32, 760u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width * S, height * S)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let area = root.titled(plot.title, font(18)).map_err(draw_err)?;
        let (left, right) = area.split_horizontally(px(560));
        let margin = px(14);
        let (x_labels, y_labels) = (px(50), px(70));
        let line_entry = |colour: RGBColor, w: u32| {
            move |(x, y): (i32, i32)| {
                PathElement::new(vec![(x, y), (x + ipx(20), y)], colour.stroke_width(px(w)))
            }
        };

        // The close-up's region: the paths, padded.
        let zoom_data = Bounds::of(path_points.iter().copied());
        let extent = (zoom_data.x1 - zoom_data.x0)
            .max(zoom_data.y1 - zoom_data.y0)
            .max(0.002);

        for (panel, close_up) in [(&left, false), (&right, true)] {
            let (aw, ah) = panel.dim_in_pixel();
            let pw = aw.saturating_sub(2 * margin + y_labels).max(10) as f64;
            let ph = ah.saturating_sub(2 * margin + x_labels).max(10) as f64;
            let r = if close_up {
                zoom_data.equal_aspect(0.12 * extent, pw, ph)
            } else {
                let mut all: Vec<(f64, f64)> = shapes.iter().flatten().flatten().copied().collect();
                all.extend(plate);
                all.extend(unloaded);
                all.extend(path_points.iter().copied());
                all.push((0.0, 0.0));
                Bounds::of(all).equal_aspect(0.06 * length, pw, ph)
            };
            let mut chart = ChartBuilder::on(panel)
                .margin(margin)
                .caption(
                    if close_up {
                        "close-up: targets and predicted tip path"
                    } else {
                        "robot and backbone shapes along the trajectory"
                    },
                    font(15),
                )
                .x_label_area_size(x_labels)
                .y_label_area_size(y_labels)
                .build_cartesian_2d(r.x0..r.x1, r.y0..r.y1)
                .map_err(draw_err)?;
            draw_metre_axes(&mut chart, &r)?;
            let mut drawn: Vec<(f64, f64)> = path_points.clone();
            let labels: Vec<String> = if close_up {
                let mut l = vec![
                    "targets".to_string(),
                    PREDICTED_LABEL.to_string(),
                    "start".to_string(),
                ];
                if !plot.branch_jumps.is_empty() {
                    l.push("branch jump".into());
                }
                if !plot.unreachable.is_empty() {
                    l.push("unreachable".into());
                }
                l
            } else {
                let mut l = vec!["unloaded (straight)".to_string(), "base plate".to_string()];
                l.extend((1..=robot.sections().len()).map(|i| section_label(i, shapes.len())));
                l
            };

            if !close_up {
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
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        plate.to_vec(),
                        BLACK.stroke_width(px(5)),
                    )))
                    .map_err(draw_err)?
                    .label("base plate")
                    .legend(line_entry(BLACK, 5));
                if base.offset_m > 0.0 {
                    chart
                        .draw_series(std::iter::once(PathElement::new(
                            vec![(0.0, 0.0), first],
                            BLACK.mix(0.6).stroke_width(px(6)),
                        )))
                        .map_err(draw_err)?;
                }
                drawn.extend(plate);
                drawn.extend(unloaded);
            }

            // Backbone shapes, one colour per section; numbered at the tip.
            for (k, shape) in shapes.iter().enumerate() {
                for (i, pts) in shape.iter().enumerate() {
                    let colour = SECTION_COLOURS[i % SECTION_COLOURS.len()];
                    let pieces = if close_up {
                        clip(pts, &r)
                    } else {
                        vec![pts.clone()]
                    };
                    for piece in pieces {
                        drawn.extend(piece.iter().copied());
                        let series = chart
                            .draw_series(LineSeries::new(
                                piece,
                                colour.mix(0.7).stroke_width(px(2)),
                            ))
                            .map_err(draw_err)?;
                        if k == 0 && !close_up {
                            series
                                .label(section_label(i + 1, shapes.len()))
                                .legend(line_entry(colour, 2));
                        }
                    }
                }
                if let Some(&tip) = shape.last().and_then(|s| s.last()) {
                    chart
                        .draw_series(std::iter::once(
                            EmptyElement::at(tip)
                                + Circle::new((0, 0), px(3), BLACK.filled())
                                + Text::new(format!("{}", k + 1), (ipx(5), ipx(3)), font(13)),
                        ))
                        .map_err(draw_err)?;
                }
            }

            // Targets: the path and its points.
            chart
                .draw_series(std::iter::once(DashedPathElement::new(
                    plot.targets.to_vec(),
                    ipx(4),
                    ipx(3),
                    TARGET_COLOUR.stroke_width(px(1)),
                )))
                .map_err(draw_err)?;
            let anno = chart
                .draw_series(plot.targets.iter().map(|&t| {
                    EmptyElement::at(t)
                        + Circle::new(
                            (0, 0),
                            px(if close_up { 4 } else { 2 }),
                            TARGET_COLOUR.stroke_width(px(1)),
                        )
                }))
                .map_err(draw_err)?;
            if close_up {
                anno.label("targets").legend(|(x, y)| {
                    EmptyElement::at((x + ipx(10), y))
                        + Circle::new((0, 0), px(4), TARGET_COLOUR.stroke_width(px(1)))
                });
            }

            // The predicted tip path.
            for (j, run) in predicted.iter().enumerate() {
                let series = chart
                    .draw_series(LineSeries::new(
                        run.iter().copied(),
                        TIP_COLOUR.stroke_width(px(2)),
                    ))
                    .map_err(draw_err)?;
                if j == 0 && close_up {
                    series
                        .label(PREDICTED_LABEL)
                        .legend(line_entry(TIP_COLOUR, 2));
                }
                if close_up {
                    chart
                        .draw_series(
                            run.iter()
                                .map(|&p| Circle::new(p, px(2), TIP_COLOUR.filled())),
                        )
                        .map_err(draw_err)?;
                }
            }

            // The start, branch jumps and unreachable targets.
            let anno = chart
                .draw_series(std::iter::once(
                    EmptyElement::at(plot.targets[0])
                        + Circle::new((0, 0), px(6), START_COLOUR.stroke_width(px(2))),
                ))
                .map_err(draw_err)?;
            if close_up {
                anno.label("start").legend(|(x, y)| {
                    EmptyElement::at((x + ipx(10), y))
                        + Circle::new((0, 0), px(5), START_COLOUR.stroke_width(px(2)))
                });
                chart
                    .draw_series(std::iter::once(
                        EmptyElement::at(plot.targets[0])
                            + Text::new("start", (ipx(8), -ipx(18)), font(13)),
                    ))
                    .map_err(draw_err)?;
            }
            if !plot.branch_jumps.is_empty() {
                let anno = chart
                    .draw_series(plot.branch_jumps.iter().map(|&p| {
                        EmptyElement::at(p) + Circle::new((0, 0), px(6), JUMP_COLOUR.filled())
                    }))
                    .map_err(draw_err)?;
                if close_up {
                    anno.label("branch jump").legend(|(x, y)| {
                        EmptyElement::at((x + ipx(10), y))
                            + Circle::new((0, 0), px(5), JUMP_COLOUR.filled())
                    });
                }
            }
            if !plot.unreachable.is_empty() {
                let cross = |(x, y): (i32, i32)| {
                    let d = ipx(5);
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(-d, -d), (d, d)], BLACK.stroke_width(px(2)))
                        + PathElement::new(vec![(-d, d), (d, -d)], BLACK.stroke_width(px(2)))
                };
                let anno = chart
                    .draw_series(plot.unreachable.iter().map(|&(x, y)| {
                        let d = ipx(5);
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(-d, -d), (d, d)], BLACK.stroke_width(px(2)))
                            + PathElement::new(vec![(-d, d), (d, -d)], BLACK.stroke_width(px(2)))
                    }))
                    .map_err(draw_err)?;
                if close_up {
                    anno.label("unreachable")
                        .legend(move |(x, y)| cross((x + ipx(10), y)));
                }
            }

            chart
                .configure_series_labels()
                .position(legend_spot(&drawn, &r, pw, &labels))
                .margin(px(10))
                .legend_area_size(px(30))
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(200, 200, 200).stroke_width(px(1)))
                .label_font(font(13))
                .draw()
                .map_err(draw_err)?;
        }
        root.present().map_err(draw_err)?;
    }
    Ok(display_size(svg, width, height))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_the_inside() {
        let r = Bounds {
            x0: 0.0,
            x1: 1.0,
            y0: 0.0,
            y1: 1.0,
        };
        let pieces = clip(&[(-1.0, 0.5), (0.5, 0.5), (0.5, 2.0)], &r);
        assert_eq!(pieces, vec![vec![(0.0, 0.5), (0.5, 0.5), (0.5, 1.0)]]);
        let pieces = clip(&[(0.5, 0.5), (2.0, 0.5), (0.5, 0.6)], &r);
        assert_eq!(pieces.len(), 2);
        assert!(clip(&[(2.0, 2.0), (3.0, 3.0)], &r).is_empty());
    }
}
