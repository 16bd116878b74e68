//! `ancf calibrate --svg`: every pose's predicted backbone (thin), its measured markers
//! (circles) and predicted markers (crosses) joined by their residual, the held-out poses in
//! their own colour, and the five worst residuals ringed and labelled with their line.

use anyhow::Result;
use plotters::prelude::*;

use ancf_report::calibrate::Calibration;

use super::{
    display_size, draw_err, draw_legend, font, line_entry, metre_chart, px, Bounds, Chart, GREY, S,
    SECTION_COLOURS, TIP_COLOUR,
};

/// Worst residuals marked.
const WORST: usize = 5;

/// Every measured marker (circle), its prediction (cross) and the residual between them.
fn draw_markers<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, c: &Calibration) -> Result<()> {
    let measured = SECTION_COLOURS[0];
    let radius = px(3) as i32;
    let mut first = true;
    for p in &c.poses {
        for (_, m, pr) in &p.markers {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(m[0], m[1]), (pr[0], pr[1])],
                    BLACK.stroke_width(px(1)),
                )))
                .map_err(draw_err)?;
            let s = chart
                .draw_series(std::iter::once(Circle::new(
                    (m[0], m[1]),
                    radius,
                    measured.stroke_width(px(1)),
                )))
                .map_err(draw_err)?;
            if first {
                s.label("measured marker").legend(line_entry(measured, 3));
            }
            let t = chart
                .draw_series(std::iter::once(Cross::new(
                    (pr[0], pr[1]),
                    radius,
                    TIP_COLOUR.stroke_width(px(1)),
                )))
                .map_err(draw_err)?;
            if first {
                t.label("predicted marker")
                    .legend(line_entry(TIP_COLOUR, 3));
                first = false;
            }
        }
    }
    Ok(())
}

/// The SVG of a calibration.
pub fn calibration_svg(c: &Calibration) -> Result<String> {
    let length = c.robot.length_m();
    let mut all: Vec<(f64, f64)> = vec![(c.frame.x_m, c.frame.y_m)];
    for p in &c.poses {
        all.extend(p.backbone_m.iter().map(|q| (q[0], q[1])));
        for (_, m, pr) in &p.markers {
            all.push((m[0], m[1]));
            all.push((pr[0], pr[1]));
        }
    }
    let mut residuals: Vec<(f64, usize, [f64; 2])> = c
        .poses
        .iter()
        .flat_map(|p| {
            p.markers.iter().map(move |(_, m, pr)| {
                (
                    ((m[0] - pr[0]).powi(2) + (m[1] - pr[1]).powi(2)).sqrt(),
                    p.line,
                    *m,
                )
            })
        })
        .collect();
    residuals.sort_by(|a, b| b.0.total_cmp(&a.0));
    let (width, height) = (900u32, 900u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width * S, height * S)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let r = &c.report;
        let title = format!(
            "ancf calibrate: {} poses fitted, RMS {:.3} mm (start {:.3} mm)",
            r.fitted_poses,
            r.residuals.rms_m * 1e3,
            r.start_residuals.rms_m * 1e3
        );
        let area = root.titled(&title, font(18)).map_err(draw_err)?;
        let (aw, ah) = area.dim_in_pixel();
        let (margin, labels) = (px(16), px(70));
        let pw = f64::from(aw.saturating_sub(2 * margin + labels).max(10));
        let ph = f64::from(ah.saturating_sub(2 * margin + px(50)).max(10));
        let b = Bounds::of(all.iter().copied()).equal_aspect(0.08 * length, pw, ph);
        let mut chart = metre_chart(&area, margin, None, &b)?;
        let held = RGBColor(148, 103, 189);
        for p in &c.poses {
            let colour = if p.held_out { held } else { GREY };
            let line: Vec<(f64, f64)> = p.backbone_m.iter().map(|q| (q[0], q[1])).collect();
            chart
                .draw_series(std::iter::once(PathElement::new(
                    line,
                    colour.mix(0.5).stroke_width(px(1)),
                )))
                .map_err(draw_err)?;
        }
        draw_markers(&mut chart, c)?;
        for (k, (d, line, m)) in residuals.iter().take(WORST).enumerate() {
            let s = chart
                .draw_series(std::iter::once(Circle::new(
                    (m[0], m[1]),
                    px(9) as i32,
                    RED.stroke_width(px(2)),
                )))
                .map_err(draw_err)?;
            if k == 0 {
                s.label(format!("worst {WORST} residuals (line: mm)"))
                    .legend(line_entry(RED, 2));
            }
            chart
                .draw_series(std::iter::once(Text::new(
                    format!("{line}: {:.2}", d * 1e3),
                    (m[0] + 0.01 * length, m[1] + 0.01 * length),
                    font(12).color(&RED),
                )))
                .map_err(draw_err)?;
        }
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(0.0, 0.0); 1],
                GREY.stroke_width(px(1)),
            )))
            .map_err(draw_err)?
            .label("predicted backbones (held out in purple)")
            .legend(line_entry(GREY, 1));
        draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 8, 13)?;
        root.present().map_err(draw_err)?;
    }
    Ok(display_size(svg, width, height))
}
