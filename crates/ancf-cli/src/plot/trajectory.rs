//! SVG drawing of a tracked trajectory (`ancf track --svg`): on the left the whole robot with
//! a few backbone shapes along the trajectory, on the right a close-up of the targets and the
//! tip path the model predicts for the computed pressures. Same style as the backbone plot:
//! equal axes in metres, supersampled, a legend in the emptiest corner.

use ancf_report::replay::{PressureRow, Replayer};
use ancf_report::{Model, Names, PointStatus};
use anyhow::{anyhow, Result};
use nalgebra::Vector4;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use plotters::coord::Shift;

use super::{
    base_plate, display_size, draw_err, draw_legend, draw_offset, draw_plate, draw_unloaded, font,
    ipx, line_entry, metre_chart, px, sample_backbone, Bounds, Chart, S, SECTION_COLOURS,
    TIP_COLOUR,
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

/// What the panels draw, m: the shapes sampled, the predicted path in runs, and the base.
struct Scene {
    shapes: Vec<Vec<Vec<(f64, f64)>>>,
    predicted: Vec<Vec<(f64, f64)>>,
    /// Targets and predicted tips: what the close-up frames.
    path_points: Vec<(f64, f64)>,
    plate: [(f64, f64); 2],
    unloaded: [(f64, f64); 2],
    first: (f64, f64),
}

impl Scene {
    fn new(plot: &TrajectoryPlot<'_>) -> Self {
        let robot = plot.robot;
        let length = robot.length_m();
        let base = robot.base();
        let (sa, ca) = base.angle_rad.sin_cos();
        let first = (base.offset_m * ca, base.offset_m * sa);
        let predicted = runs(plot.predicted);
        let path_points = plot
            .targets
            .iter()
            .copied()
            .chain(predicted.iter().flatten().copied())
            .collect();
        Scene {
            shapes: plot
                .shapes
                .iter()
                .map(|nodes| sample_backbone(robot, nodes))
                .collect(),
            predicted,
            path_points,
            plate: base_plate(robot),
            unloaded: [first, (first.0 + ca * length, first.1 + sa * length)],
            first,
        }
    }

    /// The bounds of a panel of `pw × ph` pixels: the paths padded (close-up), or
    /// everything.
    fn bounds(&self, robot: &ancf_core::Robot<f64>, close_up: bool, pw: f64, ph: f64) -> Bounds {
        if close_up {
            let zoom = Bounds::of(self.path_points.iter().copied());
            let extent = (zoom.x1 - zoom.x0).max(zoom.y1 - zoom.y0).max(0.002);
            zoom.equal_aspect(0.12 * extent, pw, ph)
        } else {
            let mut all: Vec<(f64, f64)> =
                self.shapes.iter().flatten().flatten().copied().collect();
            all.extend(self.plate);
            all.extend(self.unloaded);
            all.extend(self.path_points.iter().copied());
            all.push((0.0, 0.0));
            Bounds::of(all).equal_aspect(0.06 * robot.length_m(), pw, ph)
        }
    }
}

/// The labels of a panel's legend, in the order they are drawn.
fn legend_labels(plot: &TrajectoryPlot<'_>, close_up: bool, shapes: usize) -> Vec<String> {
    if close_up {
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
        l.extend((1..=plot.robot.sections().len()).map(|i| section_label(i, shapes)));
        l
    }
}

/// Backbone shapes, one colour per section (clipped to the close-up); numbered at the tip.
fn draw_shapes<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    scene: &Scene,
    r: &Bounds,
    close_up: bool,
    drawn: &mut Vec<(f64, f64)>,
) -> Result<()> {
    let count = scene.shapes.len();
    for (k, shape) in scene.shapes.iter().enumerate() {
        for (i, pts) in shape.iter().enumerate() {
            let colour = SECTION_COLOURS[i % SECTION_COLOURS.len()];
            let pieces = if close_up {
                clip(pts, r)
            } else {
                vec![pts.clone()]
            };
            for piece in pieces {
                drawn.extend(piece.iter().copied());
                let series = chart
                    .draw_series(LineSeries::new(piece, colour.mix(0.7).stroke_width(px(2))))
                    .map_err(draw_err)?;
                if k == 0 && !close_up {
                    series
                        .label(section_label(i + 1, count))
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
    Ok(())
}

/// The targets (their path and points) and the predicted tip path.
fn draw_paths<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    plot: &TrajectoryPlot<'_>,
    scene: &Scene,
    close_up: bool,
) -> Result<()> {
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
    for (j, run) in scene.predicted.iter().enumerate() {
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
    Ok(())
}

/// The start, the branch jumps and the unreachable targets.
fn draw_markers<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    plot: &TrajectoryPlot<'_>,
    close_up: bool,
) -> Result<()> {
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
        let anno =
            chart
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
    Ok(())
}

/// One panel: the whole robot with the shapes (left), or the close-up of the paths.
fn draw_panel(
    panel: &DrawingArea<SVGBackend<'_>, Shift>,
    plot: &TrajectoryPlot<'_>,
    scene: &Scene,
    close_up: bool,
) -> Result<()> {
    let margin = px(14);
    let (x_labels, y_labels) = (px(50), px(70));
    let (aw, ah) = panel.dim_in_pixel();
    let pw = aw.saturating_sub(2 * margin + y_labels).max(10) as f64;
    let ph = ah.saturating_sub(2 * margin + x_labels).max(10) as f64;
    let r = scene.bounds(plot.robot, close_up, pw, ph);
    let caption = if close_up {
        "close-up: targets and predicted tip path"
    } else {
        "robot and backbone shapes along the trajectory"
    };
    let mut chart = metre_chart(panel, margin, Some(caption), &r)?;
    let mut drawn: Vec<(f64, f64)> = scene.path_points.clone();
    let labels = legend_labels(plot, close_up, scene.shapes.len());
    if !close_up {
        draw_unloaded(&mut chart, scene.unloaded)?;
        draw_plate(&mut chart, scene.plate)?;
        draw_offset(&mut chart, plot.robot, scene.first)?;
        drawn.extend(scene.plate);
        drawn.extend(scene.unloaded);
    }
    draw_shapes(&mut chart, scene, &r, close_up, &mut drawn)?;
    draw_paths(&mut chart, plot, scene, close_up)?;
    draw_markers(&mut chart, plot, close_up)?;
    draw_legend(&mut chart, legend_spot(&drawn, &r, pw, &labels), 10, 13)
}

/// Renders the drawing as an SVG document.
pub fn trajectory_svg(plot: &TrajectoryPlot<'_>) -> Result<String> {
    if plot.targets.is_empty() {
        return Err(anyhow!("nothing to plot: no targets"));
    }
    let scene = Scene::new(plot);
    let (width, height) = (1400u32, 760u32);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width * S, height * S)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_err)?;
        let area = root.titled(plot.title, font(18)).map_err(draw_err)?;
        let (left, right) = area.split_horizontally(px(560));
        draw_panel(&left, plot, &scene, false)?;
        draw_panel(&right, plot, &scene, true)?;
        root.present().map_err(draw_err)?;
    }
    Ok(display_size(svg, width, height))
}

/// What `ancf track --svg` keeps of a trajectory as it is tracked: the points it will draw,
/// already thinned, and the predicted tip path, replayed row by row as the pressures come
/// (warm-started along the sequence, as the robot would move). Nothing is kept per point:
/// memory does not grow with the trajectory.
#[derive(Debug)]
pub struct Sketch<'a> {
    model: &'a Model,
    replayer: Replayer<'a>,
    targets: PathThinner,
    predicted: PathThinner,
    unreachable: Markers,
    branch_jumps: Markers,
    /// Row indices whose equilibrium (or the next solved one) is drawn as a shape.
    picks: Vec<usize>,
    index: usize,
    want_shape: bool,
    shape_nodes: Vec<Vec<Vector4<f64>>>,
}

impl<'a> Sketch<'a> {
    /// A sketch of a trajectory of `targets` (all its points, for the scale and the number
    /// of rows) on `model`, with `shapes` backbone shapes evenly spaced over the rows.
    pub fn new(
        model: &'a Model,
        label: &'a str,
        payload_kg: f64,
        targets: impl ExactSizeIterator<Item = (f64, f64)>,
        shapes: usize,
    ) -> Result<Self> {
        let n = targets.len();
        // What a picture can show: steps under 1/1000 of the drawing's extent merge, at
        // most MAX_PATH points per path and MAX_MARKERS markers per kind (a 200 k-point
        // track made a 60 MB SVG).
        let step = extent(targets) / 1000.0;
        let k = shapes.min(n);
        let mut picks: Vec<usize> = (0..k)
            .map(|j| if k == 1 { 0 } else { j * (n - 1) / (k - 1) })
            .collect();
        picks.dedup();
        Ok(Sketch {
            model,
            replayer: Replayer::new(model, label, payload_kg, Names::Flags)?,
            targets: PathThinner::new(step),
            predicted: PathThinner::new(step),
            unreachable: Markers::default(),
            branch_jumps: Markers::default(),
            picks,
            index: 0,
            want_shape: false,
            shape_nodes: Vec::new(),
        })
    }

    /// One more point: its target, what happened, and the pressures it gives the robot
    /// (replayed now for the predicted path).
    pub fn add(
        &mut self,
        x_m: f64,
        y_m: f64,
        status: &PointStatus,
        row: &PressureRow,
    ) -> Result<()> {
        self.targets.push(Some((x_m, y_m)));
        match status {
            PointStatus::Unreachable(_) => self.unreachable.push((x_m, y_m)),
            PointStatus::BranchJump(_) => self.branch_jumps.push((x_m, y_m)),
            _ => {}
        }
        let r = self.replayer.step(row)?;
        self.want_shape |= self.picks.binary_search(&self.index).is_ok();
        self.index += 1;
        match &r.solution {
            Some(s) => {
                self.predicted.push(Some((s.tip().x_m, s.tip().y_m)));
                if self.want_shape {
                    self.shape_nodes.push(s.config.nodes().to_vec());
                    self.want_shape = false;
                }
            }
            None => self.predicted.push(None),
        }
        Ok(())
    }

    /// The drawing: targets, the model-predicted tip path and the backbone shapes.
    pub fn svg(self, title: &str) -> Result<String> {
        let targets: Vec<(f64, f64)> = self.targets.finish().into_iter().flatten().collect();
        let predicted = self.predicted.finish();
        trajectory_svg(&TrajectoryPlot {
            robot: self.model.robot(),
            targets: &targets,
            predicted: &predicted,
            unreachable: &self.unreachable.points,
            branch_jumps: &self.branch_jumps.points,
            shapes: &self.shape_nodes,
            title,
        })
    }
}

/// Most markers of one kind in a drawing.
const MAX_MARKERS: usize = 2000;

/// The larger side of the points' bounding box, m (0 for none).
fn extent(points: impl Iterator<Item = (f64, f64)>) -> f64 {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut any = false;
    for (x, y) in points {
        any = true;
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if any {
        (x1 - x0).max(y1 - y0)
    } else {
        0.0
    }
}

/// Most points of one drawn path (a path that goes round many times keeps every k-th).
const MAX_PATH: usize = 5_000;

/// A point of a drawn path: planar `(x, y)` or spatial `[x, y, z]`, m.
pub(crate) trait PathPoint: Copy {
    /// The distance to `other`, m.
    fn distance(&self, other: &Self) -> f64;
}

impl PathPoint for (f64, f64) {
    fn distance(&self, o: &Self) -> f64 {
        (self.0 - o.0).hypot(self.1 - o.1)
    }
}

impl PathPoint for [f64; 3] {
    fn distance(&self, o: &Self) -> f64 {
        ((self[0] - o[0]).powi(2) + (self[1] - o[1]).powi(2) + (self[2] - o[2]).powi(2)).sqrt()
    }
}

/// A polyline with gaps (`None`), thinned as it streams in: points closer than `step` to
/// the last one kept merge (the last point of each run is always kept), and when more than
/// [`MAX_PATH`] remain every other one goes and from then on only every k-th is kept
/// (k doubling each time). Memory stays under [`MAX_PATH`] points.
#[derive(Debug)]
pub(crate) struct PathThinner<P = (f64, f64)> {
    step: f64,
    out: Vec<Option<P>>,
    points: usize,
    last_kept: Option<P>,
    /// The latest point not written (written if its run ends with it).
    pending: Option<P>,
    stride: usize,
    merged: usize,
}

impl<P: PathPoint> PathThinner<P> {
    pub(crate) fn new(step: f64) -> Self {
        PathThinner {
            step,
            out: Vec::new(),
            points: 0,
            last_kept: None,
            pending: None,
            stride: 1,
            merged: 0,
        }
    }

    pub(crate) fn push(&mut self, p: Option<P>) {
        match p {
            Some(p) => {
                let far = self.last_kept.is_none_or(|k| p.distance(&k) >= self.step);
                if !far {
                    self.pending = Some(p);
                    return;
                }
                self.last_kept = Some(p);
                self.merged += 1;
                if self.merged % self.stride == 0 {
                    self.pending = None;
                    self.out.push(Some(p));
                    self.points += 1;
                    if self.points > MAX_PATH {
                        self.halve();
                    }
                } else {
                    self.pending = Some(p);
                }
            }
            None => {
                self.flush();
                self.out.push(None);
                self.last_kept = None;
            }
        }
    }

    /// Every other point of each run goes (a run's first and last stay).
    fn halve(&mut self) {
        let old = std::mem::take(&mut self.out);
        let mut k = 0;
        for (i, p) in old.iter().enumerate() {
            let run_end = old.get(i + 1).is_none_or(Option::is_none);
            match p {
                None => {
                    self.out.push(None);
                    k = 0;
                }
                Some(_) => {
                    if k % 2 == 0 || run_end {
                        self.out.push(*p);
                    }
                    k += 1;
                }
            }
        }
        self.points = self.out.iter().flatten().count();
        self.stride *= 2;
    }

    fn flush(&mut self) {
        if let Some(p) = self.pending.take() {
            self.out.push(Some(p));
            self.points += 1;
        }
    }

    pub(crate) fn finish(mut self) -> Vec<Option<P>> {
        self.flush();
        self.out
    }
}

/// Markers of one kind, thinned as they stream in to at most [`MAX_MARKERS`] (every other
/// one goes when full, then every k-th is kept).
#[derive(Debug)]
pub(crate) struct Markers<P = (f64, f64)> {
    pub(crate) points: Vec<P>,
    seen: usize,
    stride: usize,
}

impl<P> Default for Markers<P> {
    fn default() -> Self {
        Markers {
            points: Vec::new(),
            seen: 0,
            stride: 0,
        }
    }
}

impl<P: Copy> Markers<P> {
    pub(crate) fn push(&mut self, p: P) {
        let stride = self.stride.max(1);
        if self.seen % stride == 0 {
            self.points.push(p);
            if self.points.len() > MAX_MARKERS {
                self.points = self.points.iter().step_by(2).copied().collect();
                self.stride = stride * 2;
            }
        }
        self.seen += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thin_path(points: &[Option<(f64, f64)>], step: f64) -> Vec<Option<(f64, f64)>> {
        let mut t = PathThinner::new(step);
        for p in points {
            t.push(*p);
        }
        t.finish()
    }

    #[test]
    fn decimation_keeps_the_shape_and_the_gaps() {
        let line: Vec<Option<(f64, f64)>> = (0..=1000)
            .map(|i| Some((f64::from(i) * 1e-4, 0.0)))
            .collect();
        let d = thin_path(&line, 1e-2);
        // 0.1 m in 1 cm steps: 11 points, both ends kept.
        assert_eq!(d.len(), 11);
        assert_eq!(d.first(), line.first());
        assert_eq!(d.last(), line.last());
        let broken: Vec<Option<(f64, f64)>> = line
            .iter()
            .enumerate()
            .map(|(i, &p)| if i == 500 { None } else { p })
            .collect();
        let d = thin_path(&broken, 1e-2);
        assert_eq!(d.iter().filter(|p| p.is_none()).count(), 1);
        // Both runs keep their ends.
        assert!(d.contains(&line[499]) && d.contains(&line[501]));
        // A million points round a circle 20 times: bounded, ends kept, every kept point
        // on the circle.
        let n = 1_000_000;
        let circle: Vec<Option<(f64, f64)>> = (0..n)
            .map(|i| {
                let a = f64::from(i) * 40.0 * std::f64::consts::PI / f64::from(n);
                Some((0.02 * a.cos(), 0.02 * a.sin()))
            })
            .collect();
        let d = thin_path(&circle, 0.04 / 1000.0);
        assert!(
            d.len() <= MAX_PATH + 1 && d.len() > MAX_PATH / 4,
            "{}",
            d.len()
        );
        assert_eq!(d.last(), circle.last());
        assert_eq!(d.first(), circle.first());
        let mut m = Markers::default();
        for i in 0..1000 {
            m.push((f64::from(i), 0.0));
        }
        assert_eq!(m.points.len(), 1000);
        for i in 1000..10_000 {
            m.push((f64::from(i), 0.0));
        }
        assert!(m.points.len() <= MAX_MARKERS && m.points.len() > MAX_MARKERS / 4);
    }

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
