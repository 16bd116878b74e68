//! The occupancy grid behind both area estimators (see [`crate::Estimator`]), its hole
//! filling and its traced outer boundary.
//!
//! Samples mark square cells of side `h`: [`OccupancyGrid::insert`] the cell a tip falls in
//! (the plain Monte Carlo grid), [`OccupancyGrid::insert_zonotope`] every cell whose centre
//! lies in the linearised image of the sample's pressure cell (the default estimator). The
//! estimate is
//!
//! > **area = (marked cells + enclosed empty cells) · h²**
//!
//! where an empty cell is *enclosed* when it cannot be reached from outside the grid through
//! edge-adjacent empty cells (the holes that random sampling leaves inside the workspace are
//! filled; a gap open to the outside is not). The boundary is the outer edge of the largest
//! edge-connected patch of cells, traced along cell edges and drawn through the edge
//! midpoints (which cuts each convex corner by `h²/8` and adds as much at each concave one:
//! the polygon's area is the patch's minus `h²/2`).
//!
//! **Why the point grid converges, slowly.** For a fixed cell, more samples can only mark
//! more cells, and once every cell that the reachable set overlaps holds a sample the count
//! stops changing: the estimate rises to the area of the set dilated to whole cells, which
//! exceeds the true area by about half a cell along the boundary (`≈ perimeter · h / 2`).
//! Shrinking `h` removes that excess, but a smaller cell needs more samples to be filled, so
//! `h` must fall more slowly than `1/√N`. [`default_cell_m`] ties `h` to the sample count so:
//! `h = 0.2 L / N^{1/3}`. Where the pressure-to-tip map stretches the box, samples are thin
//! and the point grid stays low for long (the paper robot with its base horizontal: −19 % at
//! 20 000 samples, −3 % at 160 000), which is why it is not the default.
//!
//! **Why the cell images converge fast.** Marking by cell *centres* has no half-cell bias,
//! and the images cover the thinly sampled regions, so the estimate hardly depends on `h` or
//! on the sample count; what is left is the second-order error of the linearisation (cells
//! that straddle a fold of the map reach a little past it), which falls as `1/N` (hanging
//! down: 388.1 / 387.9 / 387.7 cm² at 10 000 / 20 000 / 80 000 samples).

use ancf_core::Robot;

/// The default cell size, m: `h = 0.2 · L / N^{1/3}` for a robot of flexible length `L` plus
/// base offset, and `N` samples. For the paper robot (`L` = 0.3056 m) and the default 20 000
/// samples that is 2.25 mm; halving `h` takes 8 times the samples.
///
/// Why `N^{-1/3}`: with `A ≈ a L²` the workspace area, the mean number of samples per cell is
/// `N h² / A = (0.04 / a) N^{1/3}`, which grows with `N`, so the fraction of cells left
/// empty by chance (which makes the boundary ragged and the estimate low) falls while the
/// boundary excess `∝ h` falls as well.
pub fn default_cell_m(robot: &Robot<f64>, samples: usize) -> f64 {
    let reach = robot.reach_m() + robot.base().offset_m;
    0.2 * reach / (samples.max(1) as f64).cbrt()
}

/// Cells of the grid: a square around the base, wide enough for any tip of an inextensible
/// robot (its reach plus 10 %, for the penalty stretch), plus a margin of empty cells.
#[derive(Clone, Debug)]
pub struct OccupancyGrid {
    origin: [f64; 2],
    cell_m: f64,
    nx: usize,
    ny: usize,
    cells: Vec<bool>,
    outside: usize,
    marked: usize,
}

/// The estimate of a filled grid.
#[derive(Clone, Debug, PartialEq)]
pub struct AreaEstimate {
    /// Occupied plus enclosed cells, times the cell area, m².
    pub area_m2: f64,
    /// The outer boundary of the largest patch, counter-clockwise, m; closed implicitly (the
    /// last vertex connects to the first). Empty when no cell is occupied.
    pub boundary_m: Vec<[f64; 2]>,
    /// Cells holding at least one sample.
    pub occupied_cells: usize,
    /// Empty cells counted because they are enclosed.
    pub filled_cells: usize,
    /// Edge-connected patches of counted cells (1 for a connected workspace; more when
    /// outlying samples or separate branches are present).
    pub patches: usize,
    /// The cell size, m.
    pub cell_m: f64,
}

impl OccupancyGrid {
    /// An empty grid of cell `cell_m` (m) covering everything `robot`'s tip can reach.
    ///
    /// # Panics
    /// When `cell_m` is not positive and finite or so small that the grid would exceed 2³²
    /// cells.
    pub fn for_robot(robot: &Robot<f64>, cell_m: f64) -> Self {
        assert!(
            cell_m.is_finite() && cell_m > 0.0,
            "cell size must be positive"
        );
        let b = robot.base();
        let (s, c) = b.angle_rad.sin_cos();
        let centre = [b.offset_m * c, b.offset_m * s];
        let half = 1.1 * robot.reach_m() + cell_m;
        let n = (2.0 * half / cell_m).ceil() as usize + 2;
        assert!(
            (n as f64) * (n as f64) < 4.0e9,
            "cell size too small for the robot's reach"
        );
        let origin = [centre[0] - half - cell_m, centre[1] - half - cell_m];
        OccupancyGrid {
            origin,
            cell_m,
            nx: n,
            ny: n,
            cells: vec![false; n * n],
            outside: 0,
            marked: 0,
        }
    }

    /// The cell size, m.
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Whether a point, m, falls in the grid's inner part (all but the outermost ring of
    /// cells, which stays empty so that the outside is connected).
    fn contains(&self, p: [f64; 2]) -> bool {
        let fx = (p[0] - self.origin[0]) / self.cell_m;
        let fy = (p[1] - self.origin[1]) / self.cell_m;
        fx >= 1.0 && fy >= 1.0 && fx < (self.nx - 1) as f64 && fy < (self.ny - 1) as f64
    }

    /// Marks the cell of a tip position, m. Returns `false` (and counts it) for a point off
    /// the grid, which no tip of the robot should reach.
    pub fn insert(&mut self, p: [f64; 2]) -> bool {
        if !self.contains(p) {
            self.outside += 1;
            return false;
        }
        let fx = (p[0] - self.origin[0]) / self.cell_m;
        let fy = (p[1] - self.origin[1]) / self.cell_m;
        let k = fy as usize * self.nx + fx as usize;
        if !self.cells[k] {
            self.cells[k] = true;
            self.marked += 1;
        }
        true
    }

    /// Marks every cell whose centre lies in the zonotope `centre + Σ_i t_i g_i`,
    /// `t_i ∈ [lo_i, hi_i]` (the linearised image of a pressure box around a sample, one
    /// generator `(g_i, lo_i, hi_i)` per section). With fewer than two non-zero generators
    /// (a point or a segment, as for a one-section robot) the cell of `centre` is marked
    /// instead. Returns `false` for a centre off the grid.
    pub fn insert_zonotope(
        &mut self,
        centre: [f64; 2],
        generators: &[([f64; 2], f64, f64)],
    ) -> bool {
        if !self.contains(centre) {
            self.outside += 1;
            return false;
        }
        // The zonotope as a convex polygon: c' + Σ s_i h_i, s_i ∈ [−1, 1], with half-generators
        // h_i turned into the upper half plane and sorted by angle; its vertices are then
        // v0 = c' − Σ h_i, v0 + 2h_1, v0 + 2h_1 + 2h_2, …, and back with −2h_i.
        let mut c = centre;
        let mut half: Vec<[f64; 2]> = Vec::with_capacity(generators.len());
        for &(g, lo, hi) in generators {
            let mid = 0.5 * (lo + hi);
            c[0] += mid * g[0];
            c[1] += mid * g[1];
            let w = 0.5 * (hi - lo);
            let mut h = [w * g[0], w * g[1]];
            if h[1] < 0.0 || (h[1] == 0.0 && h[0] < 0.0) {
                h = [-h[0], -h[1]];
            }
            if h[0] != 0.0 || h[1] != 0.0 {
                half.push(h);
            }
        }
        if half.len() < 2 {
            // A point or a segment: no area of its own; the centre's cell is marked.
            return self.insert(centre);
        }
        half.sort_by(|a, b| a[1].atan2(a[0]).total_cmp(&b[1].atan2(b[0])));
        let mut v = [
            c[0] - half.iter().map(|h| h[0]).sum::<f64>(),
            c[1] - half.iter().map(|h| h[1]).sum::<f64>(),
        ];
        let mut poly = Vec::with_capacity(2 * half.len());
        for sign in [2.0, -2.0] {
            for h in &half {
                poly.push(v);
                v = [v[0] + sign * h[0], v[1] + sign * h[1]];
            }
        }
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in &poly {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        // Cell index ranges whose centres can be inside (clamped to the grid's inner part).
        let h = self.cell_m;
        let to_index = |v: f64, o: f64, n: usize| ((v - o) / h - 0.5).clamp(1.0, (n - 2) as f64);
        let (i0, i1) = (
            to_index(x0, self.origin[0], self.nx).ceil() as usize,
            to_index(x1, self.origin[0], self.nx).floor() as usize,
        );
        let (j0, j1) = (
            to_index(y0, self.origin[1], self.ny).ceil() as usize,
            to_index(y1, self.origin[1], self.ny).floor() as usize,
        );
        let n = poly.len();
        for j in j0..=j1 {
            let y = self.origin[1] + (j as f64 + 0.5) * h;
            for i in i0..=i1 {
                let x = self.origin[0] + (i as f64 + 0.5) * h;
                let inside = (0..n).all(|k| {
                    let (a, b) = (poly[k], poly[(k + 1) % n]);
                    (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) >= 0.0
                });
                if inside {
                    let k = j * self.nx + i;
                    if !self.cells[k] {
                        self.cells[k] = true;
                        self.marked += 1;
                    }
                }
            }
        }
        // A zonotope that holds no cell centre marks nothing: marking its centre's cell would
        // bring back the half-cell excess of point marking wherever cells are thin (along
        // folds of the map, and everywhere once samples are dense), and the neighbours'
        // overlapping cells cover that area anyway.
        true
    }

    /// Points that fell off the grid.
    pub fn outside(&self) -> usize {
        self.outside
    }

    /// Cells marked so far.
    pub fn occupied(&self) -> usize {
        self.marked
    }

    /// Fills the holes, counts, and traces the boundary.
    pub fn estimate(&self) -> AreaEstimate {
        let (nx, ny) = (self.nx, self.ny);
        // Flood the outside through edge-adjacent empty cells from the (empty) border.
        let mut outside = vec![false; nx * ny];
        let mut stack = Vec::new();
        for i in 0..nx {
            for k in [i, (ny - 1) * nx + i] {
                push_empty(&self.cells, &mut outside, &mut stack, k);
            }
        }
        for j in 0..ny {
            for k in [j * nx, j * nx + nx - 1] {
                push_empty(&self.cells, &mut outside, &mut stack, k);
            }
        }
        while let Some(k) = stack.pop() {
            let (i, j) = (k % nx, k / nx);
            if i > 0 {
                push_empty(&self.cells, &mut outside, &mut stack, k - 1);
            }
            if i + 1 < nx {
                push_empty(&self.cells, &mut outside, &mut stack, k + 1);
            }
            if j > 0 {
                push_empty(&self.cells, &mut outside, &mut stack, k - nx);
            }
            if j + 1 < ny {
                push_empty(&self.cells, &mut outside, &mut stack, k + nx);
            }
        }
        let inside: Vec<bool> = outside.iter().map(|o| !o).collect();
        let counted = inside.iter().filter(|&&v| v).count();

        // Edge-connected patches; keep the largest for the boundary.
        let mut label = vec![0u32; nx * ny];
        let mut patches = 0u32;
        let (mut best, mut best_size, mut best_start) = (0u32, 0usize, 0usize);
        for start in 0..nx * ny {
            if !inside[start] || label[start] != 0 {
                continue;
            }
            patches += 1;
            let mut size = 0;
            label[start] = patches;
            stack.push(start);
            while let Some(k) = stack.pop() {
                size += 1;
                let (i, j) = (k % nx, k / nx);
                let mut visit = |n: usize| {
                    if inside[n] && label[n] == 0 {
                        label[n] = patches;
                        stack.push(n);
                    }
                };
                if i > 0 {
                    visit(k - 1);
                }
                if i + 1 < nx {
                    visit(k + 1);
                }
                if j > 0 {
                    visit(k - nx);
                }
                if j + 1 < ny {
                    visit(k + nx);
                }
            }
            if size > best_size {
                (best, best_size, best_start) = (patches, size, start);
            }
        }
        let boundary_m = if best_size > 0 {
            self.trace(&label, best, best_start)
        } else {
            Vec::new()
        };
        AreaEstimate {
            area_m2: counted as f64 * self.cell_m * self.cell_m,
            boundary_m,
            occupied_cells: self.marked,
            filled_cells: counted - self.marked,
            patches: patches as usize,
            cell_m: self.cell_m,
        }
    }

    /// The outer boundary of patch `id`, whose lowest-then-leftmost cell is `start` (the scan
    /// order finds that one first), as edge midpoints with collinear points removed.
    fn trace(&self, label: &[u32], id: u32, start: usize) -> Vec<[f64; 2]> {
        let nx = self.nx as i64;
        let ny = self.ny as i64;
        let inside = |i: i64, j: i64| {
            i >= 0 && j >= 0 && i < nx && j < ny && label[(j * nx + i) as usize] == id
        };
        // Directions: 0 = +x, 1 = +y, 2 = −x, 3 = −y; the patch is on the left.
        const STEP: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];
        // The cells ahead-left and ahead-right of a vertex, seen when arriving in direction d.
        let ahead = |v: (i64, i64), d: usize| -> (bool, bool) {
            let (x, y) = v;
            match d {
                0 => (inside(x, y), inside(x, y - 1)),
                1 => (inside(x - 1, y), inside(x, y)),
                2 => (inside(x - 1, y - 1), inside(x - 1, y)),
                _ => (inside(x, y - 1), inside(x - 1, y - 1)),
            }
        };
        let s = (start as i64 % nx, start as i64 / nx);
        // The start cell's bottom edge, walked in +x (nothing below it belongs to the patch).
        let (v0, d0) = (s, 0usize);
        let mut v = v0;
        let mut d = d0;
        let mut vertices: Vec<(i64, i64)> = Vec::new();
        loop {
            vertices.push(v);
            v = (v.0 + STEP[d].0, v.1 + STEP[d].1);
            let (left, right) = ahead(v, d);
            // Hug the patch: turn left unless the cell ahead-left is ours; then go straight
            // unless the cell ahead-right is ours too (diagonal neighbours are not joined).
            d = if !left {
                (d + 1) % 4
            } else if !right {
                d
            } else {
                (d + 3) % 4
            };
            if v == v0 && d == d0 {
                break;
            }
            if vertices.len() > 4 * (self.nx * self.ny) {
                break; // cannot happen for a finite patch; a guard against a logic error
            }
        }
        // Edge midpoints in doubled integer coordinates, then drop collinear ones.
        let n = vertices.len();
        let mid: Vec<(i64, i64)> = (0..n)
            .map(|k| {
                let (a, b) = (vertices[k], vertices[(k + 1) % n]);
                (a.0 + b.0, a.1 + b.1)
            })
            .collect();
        let mut keep = Vec::with_capacity(mid.len());
        for k in 0..mid.len() {
            let p = mid[(k + mid.len() - 1) % mid.len()];
            let q = mid[k];
            let r = mid[(k + 1) % mid.len()];
            let cross = (q.0 - p.0) * (r.1 - q.1) - (q.1 - p.1) * (r.0 - q.0);
            if cross != 0 {
                keep.push(q);
            }
        }
        let h = self.cell_m;
        keep.iter()
            .map(|&(x2, y2)| {
                [
                    self.origin[0] + 0.5 * x2 as f64 * h,
                    self.origin[1] + 0.5 * y2 as f64 * h,
                ]
            })
            .collect()
    }
}

fn push_empty(cells: &[bool], outside: &mut [bool], stack: &mut Vec<usize>, k: usize) {
    if !cells[k] && !outside[k] {
        outside[k] = true;
        stack.push(k);
    }
}

/// Area of a closed polygon (shoelace), m²; positive when counter-clockwise.
pub fn polygon_area_m2(points: &[[f64; 2]]) -> f64 {
    let n = points.len();
    let mut s = 0.0;
    for k in 0..n {
        let (a, b) = (points[k], points[(k + 1) % n]);
        s += a[0] * b[1] - a[1] * b[0];
    }
    0.5 * s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_with(cells: &[(usize, usize)]) -> OccupancyGrid {
        let robot = Robot::paper();
        let mut g = OccupancyGrid::for_robot(&robot, 0.01);
        for &(i, j) in cells {
            let x = g.origin[0] + (i as f64 + 0.5) * g.cell_m;
            let y = g.origin[1] + (j as f64 + 0.5) * g.cell_m;
            assert!(g.insert([x, y]));
        }
        g
    }

    #[test]
    fn a_ring_is_filled_and_traced() {
        let mut ring = Vec::new();
        for i in 10..15 {
            for j in 10..15 {
                if i == 10 || i == 14 || j == 10 || j == 14 {
                    ring.push((i, j));
                }
            }
        }
        let e = grid_with(&ring).estimate();
        assert_eq!(e.occupied_cells, 16);
        assert_eq!(e.filled_cells, 9);
        assert!((e.area_m2 - 25.0 * 1e-4).abs() < 1e-12);
        assert_eq!(e.patches, 1);
        // A 5 × 5 square through its edge midpoints: an octagon of area 25 − 1/2 cells.
        assert_eq!(e.boundary_m.len(), 8);
        let a = polygon_area_m2(&e.boundary_m);
        assert!((a - 24.5e-4).abs() < 1e-12, "{a}");
    }

    #[test]
    fn a_notch_open_to_the_outside_is_not_filled() {
        // A U shape: the notch connects to the outside.
        let mut u = Vec::new();
        for i in 10..15 {
            for j in 10..15 {
                if !(i == 12 && j >= 11) {
                    u.push((i, j));
                }
            }
        }
        let e = grid_with(&u).estimate();
        assert_eq!(e.filled_cells, 0);
        assert_eq!(e.occupied_cells, 21);
        let a = polygon_area_m2(&e.boundary_m);
        // Rectilinear polygon with 6 convex − 2 concave... net 4 more convex corners: −h²/2.
        assert!((a - 20.5e-4).abs() < 1e-12, "{a}");
    }

    #[test]
    fn diagonal_cells_are_separate_patches() {
        let e = grid_with(&[(10, 10), (11, 11), (20, 20), (20, 21)]).estimate();
        assert_eq!(e.patches, 3);
        // The largest is the 1 × 2 pair.
        assert!((polygon_area_m2(&e.boundary_m) - 1.5e-4).abs() < 1e-12);
    }
}
