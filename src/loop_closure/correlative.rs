//! The loop-closure scan matcher: an exhaustive correlative search over a window of
//! translations and rotations, made fast by branch and bound over a pyramid of max-pooled
//! grids (Olson, "Real-time correlative scan matching", ICRA 2009; Hess, Kohler, Rapp and
//! Andor, "Real-time loop closure in 2D LIDAR SLAM", ICRA 2016). docs/LOOP_CLOSURE.md,
//! "Matching a scan against a submap".
//!
//! The score of a pose is the mean, over the scan's points, of the [`LookupGrid`] value of
//! the cell each point falls in: 1 on an occupied cell of the submap, falling off as a
//! Gaussian of the distance to it. Level `h` of the pyramid holds, at each cell, the largest
//! level-0 value in the `2^h × 2^h` block of cells that starts there, so a level-`h` score
//! bounds the score of every translation in that block from above: a block whose bound
//! cannot beat the best score found so far is never opened. The result is the exact best of
//! the whole window at the grid's resolution (cells and the angular step), as a brute-force
//! search would find it.

use rayon::prelude::*;

use crate::pose::Pose2;

/// A dense grid of hit likelihoods in [0, 1] around a submap, and its max-pooled pyramid.
#[derive(Clone, Debug)]
pub struct LookupGrid {
    resolution: f64,
    /// World coordinates of cell (0, 0)'s lower-left corner, metres.
    origin: (f64, f64),
    width: usize,
    height: usize,
    /// The likelihood itself (level 0), `[y * width + x]`.
    base: Vec<f32>,
    /// Levels 1 to depth, `upper[h − 1][y * width + x]`: each value in 1/255 steps, rounded
    /// up, so a level still bounds the one below from above (the search's bounds stay
    /// bounds and its optimum is the same) at a quarter of the memory of `f32`.
    upper: Vec<Vec<u8>>,
}

/// The step of the pyramid levels' values.
const LEVEL_STEP: f32 = 1.0 / 255.0;

/// `v` (0 to 1) in [`LEVEL_STEP`]s, rounded up: `quantised_up(v) as f32 * LEVEL_STEP >= v`.
fn quantised_up(v: f32) -> u8 {
    let mut q = (v * 255.0).ceil().clamp(0.0, 255.0) as u8;
    while q < 255 && (q as f32) * LEVEL_STEP < v {
        q += 1;
    }
    q
}

impl LookupGrid {
    /// A lookup grid of `resolution` metres covering the occupied `cells` (world coordinates
    /// of their centres) with a margin, each smeared by a Gaussian of `sigma` metres (cut at
    /// 3σ), and `depth` pyramid levels above the base.
    pub fn new(cells: &[(f64, f64)], resolution: f64, sigma: f64, depth: usize) -> Self {
        let reach = (3.0 * sigma / resolution).ceil() as i64;
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for &(x, y) in cells {
            x0 = x0.min(x);
            y0 = y0.min(y);
            x1 = x1.max(x);
            y1 = y1.max(y);
        }
        if cells.is_empty() {
            (x0, y0, x1, y1) = (0.0, 0.0, 0.0, 0.0);
        }
        // Below the data, 2^depth empty cells: a block of any level that starts at a
        // negative index then lies wholly outside, where `value` rightly says 0. (Above it,
        // the pyramid's own construction treats cells past the edge as 0.)
        let margin = (reach + 1) as f64 * resolution;
        let low = margin + (1usize << depth) as f64 * resolution;
        // Whole cells below the lowest centre and half a cell: a cell centre given on the
        // submap's own grid (`submap::occupied_cells`) falls in the middle of a cell here,
        // never on an edge where rounding would move it by one.
        let origin = (
            x0 - 0.5 * resolution - (low / resolution).ceil() * resolution,
            y0 - 0.5 * resolution - (low / resolution).ceil() * resolution,
        );
        let width = (((x1 - x0) + low + margin) / resolution).ceil() as usize + 1;
        let height = (((y1 - y0) + low + margin) / resolution).ceil() as usize + 1;
        let mut base = vec![0f32; width * height];
        let mut kernel = Vec::new();
        for dy in -reach..=reach {
            for dx in -reach..=reach {
                let d2 = ((dx * dx + dy * dy) as f64) * resolution * resolution;
                if d2 <= 9.0 * sigma * sigma {
                    kernel.push((dx, dy, (-d2 / (2.0 * sigma * sigma)).exp() as f32));
                }
            }
        }
        for &(x, y) in cells {
            let cx = ((x - origin.0) / resolution).floor() as i64;
            let cy = ((y - origin.1) / resolution).floor() as i64;
            for &(dx, dy, v) in &kernel {
                let (px, py) = (cx + dx, cy + dy);
                if px >= 0 && py >= 0 && (px as usize) < width && (py as usize) < height {
                    let cell = &mut base[py as usize * width + px as usize];
                    *cell = cell.max(v);
                }
            }
        }
        let mut upper = Vec::with_capacity(depth);
        let mut below = base.clone();
        for h in 1..=depth {
            let half = 1usize << (h - 1);
            // max over [x, x + 2^h) from two blocks of 2^(h-1) at x and x + 2^(h-1)
            // Row by row, in parallel on the caller's rayon pool (each row is computed alone,
            // so the result does not depend on the threads).
            let mut rows = vec![0f32; width * height];
            rows.par_chunks_mut(width).enumerate().for_each(|(y, out)| {
                let row = &below[y * width..(y + 1) * width];
                for (x, o) in out.iter_mut().enumerate() {
                    let b = if x + half < width { row[x + half] } else { 0.0 };
                    *o = row[x].max(b);
                }
            });
            let mut level = vec![0f32; width * height];
            level
                .par_chunks_mut(width)
                .enumerate()
                .for_each(|(y, out)| {
                    let a = &rows[y * width..(y + 1) * width];
                    let b = (y + half < height)
                        .then(|| &rows[(y + half) * width..(y + half + 1) * width]);
                    for (x, o) in out.iter_mut().enumerate() {
                        *o = a[x].max(b.map_or(0.0, |b| b[x]));
                    }
                });
            upper.push(level.par_iter().map(|&v| quantised_up(v)).collect());
            below = level;
        }
        Self {
            resolution,
            origin,
            width,
            height,
            base,
            upper,
        }
    }

    /// Cell size, metres.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    #[inline]
    fn value(&self, level: usize, x: i64, y: i64) -> f32 {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return 0.0;
        }
        let i = y as usize * self.width + x as usize;
        match level {
            0 => self.base[i],
            h => self.upper[h - 1][i] as f32 * LEVEL_STEP,
        }
    }

    /// The cell a world point falls in.
    #[inline]
    fn cell_of(&self, x: f64, y: f64) -> (i64, i64) {
        (
            ((x - self.origin.0) / self.resolution).floor() as i64,
            ((y - self.origin.1) / self.resolution).floor() as i64,
        )
    }

    /// The level-0 score of `points` (robot frame, metres) with the robot at `pose`.
    pub fn score(&self, points: &[[f64; 2]], pose: &Pose2) -> f64 {
        if points.is_empty() {
            return 0.0;
        }
        let total: f64 = points
            .iter()
            .map(|p| {
                let (x, y) = pose.transform_point(p[0], p[1]);
                let (cx, cy) = self.cell_of(x, y);
                self.value(0, cx, cy) as f64
            })
            .sum();
        total / points.len() as f64
    }
}

/// The window of a search around an initial pose.
#[derive(Clone, Copy, Debug)]
pub struct SearchWindow {
    /// Half-width of the translation window, metres (in x and in y).
    pub linear: f64,
    /// Half-width of the rotation window, radians.
    pub angular: f64,
}

/// The best pose a search found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Found {
    /// The robot pose.
    pub pose: Pose2,
    /// Its score (mean likelihood of the points, 0 to 1).
    pub score: f64,
}

/// One rotation of the scan: its points' cells relative to the initial pose's cell.
struct Rotated {
    theta: f64,
    cells: Vec<(i64, i64)>,
}

/// The angular step that moves the farthest point by about one cell.
fn angular_step(points: &[[f64; 2]], resolution: f64) -> f64 {
    let far = points
        .iter()
        .map(|p| p[0].hypot(p[1]))
        .fold(0.0f64, f64::max)
        .max(resolution);
    let c = 1.0 - resolution * resolution / (2.0 * far * far);
    c.clamp(-1.0, 1.0).acos().max(1e-4)
}

/// Branch and bound over one window; `exclude` skips leaves within (metres, radians) of a
/// pose, for the second-best search.
struct Search<'a> {
    grid: &'a LookupGrid,
    rotations: Vec<Rotated>,
    /// Cell of the initial pose's position.
    origin_cell: (i64, i64),
    /// Half-width of the window, cells.
    half: i64,
    depth: usize,
    count: f64,
    initial: Pose2,
}

impl<'a> Search<'a> {
    fn new(
        grid: &'a LookupGrid,
        points: &[[f64; 2]],
        initial: &Pose2,
        window: &SearchWindow,
    ) -> Self {
        let res = grid.resolution;
        let step = angular_step(points, res);
        let n_steps = (window.angular / step).ceil() as i64;
        let (ox, oy) = grid.cell_of(initial.x, initial.y);
        let mut rotations = Vec::new();
        for k in -n_steps..=n_steps {
            let theta = initial.theta + k as f64 * step;
            let (s, c) = theta.sin_cos();
            let cells = points
                .iter()
                .map(|p| {
                    let x = initial.x + c * p[0] - s * p[1];
                    let y = initial.y + s * p[0] + c * p[1];
                    let (cx, cy) = grid.cell_of(x, y);
                    (cx - ox, cy - oy)
                })
                .collect();
            rotations.push(Rotated { theta, cells });
        }
        let half = (window.linear / res).ceil() as i64;
        let mut depth = 0;
        while (1i64 << depth) < 2 * half + 1 && depth < grid.upper.len() {
            depth += 1;
        }
        Self {
            grid,
            rotations,
            origin_cell: (ox, oy),
            half,
            depth,
            count: points.len().max(1) as f64,
            initial: *initial,
        }
    }

    /// Mean level-`h` value of rotation `r` shifted by (dx, dy) cells.
    fn bound(&self, r: usize, h: usize, dx: i64, dy: i64) -> f64 {
        let (ox, oy) = self.origin_cell;
        let sum: f64 = self.rotations[r]
            .cells
            .iter()
            .map(|&(cx, cy)| self.grid.value(h, ox + cx + dx, oy + cy + dy) as f64)
            .sum();
        sum / self.count
    }

    fn pose_of(&self, r: usize, dx: i64, dy: i64) -> Pose2 {
        let res = self.grid.resolution;
        Pose2::new(
            self.initial.x + dx as f64 * res,
            self.initial.y + dy as f64 * res,
            self.rotations[r].theta,
        )
    }

    /// The best leaf scoring above `floor`, skipping leaves near `exclude`.
    fn run(&self, floor: f64, exclude: Option<(Pose2, f64, f64)>) -> Option<Found> {
        let mut best: Option<Found> = None;
        let mut threshold = floor;
        let top = 1i64 << self.depth;
        // Root blocks: the window split in blocks of 2^depth cells, for every rotation,
        // opened best bound first.
        let mut roots = Vec::new();
        for r in 0..self.rotations.len() {
            let mut y = -self.half;
            while y <= self.half {
                let mut x = -self.half;
                while x <= self.half {
                    roots.push((self.bound(r, self.depth, x, y), r, x, y));
                    x += top;
                }
                y += top;
            }
        }
        roots.sort_by(|a, b| {
            b.0.total_cmp(&a.0)
                .then((a.1, a.2, a.3).cmp(&(b.1, b.2, b.3)))
        });
        for (bound, r, x, y) in roots {
            if bound <= threshold {
                break;
            }
            self.descend(r, self.depth, x, y, &mut threshold, &mut best, exclude);
        }
        best
    }

    #[allow(clippy::too_many_arguments)]
    fn descend(
        &self,
        r: usize,
        h: usize,
        x: i64,
        y: i64,
        threshold: &mut f64,
        best: &mut Option<Found>,
        exclude: Option<(Pose2, f64, f64)>,
    ) {
        if h == 0 {
            if x.abs() > self.half || y.abs() > self.half {
                return;
            }
            let pose = self.pose_of(r, x, y);
            if let Some((p, lin, ang)) = exclude {
                if pose.distance(&p) < lin
                    && crate::pose::wrap_angle(pose.theta - p.theta).abs() < ang
                {
                    return;
                }
            }
            let score = self.bound(r, 0, x, y);
            if score > *threshold {
                *threshold = score;
                *best = Some(Found { pose, score });
            }
            return;
        }
        let half = 1i64 << (h - 1);
        let mut children = Vec::with_capacity(4);
        for (cx, cy) in [(x, y), (x + half, y), (x, y + half), (x + half, y + half)] {
            if cx > self.half || cy > self.half {
                continue;
            }
            children.push((self.bound(r, h - 1, cx, cy), cx, cy));
        }
        children.sort_by(|a, b| b.0.total_cmp(&a.0).then((a.1, a.2).cmp(&(b.1, b.2))));
        for (bound, cx, cy) in children {
            if bound <= *threshold {
                break;
            }
            self.descend(r, h - 1, cx, cy, threshold, best, exclude);
        }
    }
}

/// The best pose of `points` (robot frame, metres) in `grid` within `window` of `initial`,
/// if it scores above `min_score`.
pub fn best_pose(
    grid: &LookupGrid,
    points: &[[f64; 2]],
    initial: &Pose2,
    window: &SearchWindow,
    min_score: f64,
) -> Option<Found> {
    Search::new(grid, points, initial, window).run(min_score, None)
}

/// The best pose more than `apart_m` metres or `apart_rad` radians away from `found`, if any
/// scores above `floor`: a second, different fit of the scan (perceptual aliasing).
pub fn runner_up(
    grid: &LookupGrid,
    points: &[[f64; 2]],
    initial: &Pose2,
    window: &SearchWindow,
    found: &Found,
    floor: f64,
    apart: (f64, f64),
) -> Option<Found> {
    Search::new(grid, points, initial, window).run(floor, Some((found.pose, apart.0, apart.1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Occupied cell centres along the walls of an L-shaped room (5 cm spacing).
    fn room() -> Vec<(f64, f64)> {
        let mut cells = Vec::new();
        for i in 0..=160 {
            let t = i as f64 * 0.05;
            cells.push((t, 0.0)); // south wall, 8 m
            cells.push((0.0, t * 0.75)); // west wall, 6 m
            if t <= 4.0 {
                cells.push((t, 6.0)); // north wall, 4 m
            }
            if t * 0.75 <= 3.0 {
                cells.push((8.0, t * 0.75)); // east wall, 3 m
            }
        }
        for i in 0..=80 {
            let t = i as f64 * 0.05;
            cells.push((4.0, 3.0 + t * 0.75)); // inner corner, x = 4 from y = 3 to 6
            cells.push((4.0 + t, 3.0)); // y = 3 from x = 4 to 8
        }
        cells
    }

    /// The room's cells seen from `robot`, in the robot frame.
    fn points_from(cells: &[(f64, f64)], robot: &Pose2) -> Vec<[f64; 2]> {
        let inv = robot.inverse();
        cells
            .iter()
            .step_by(3)
            .map(|&(x, y)| {
                let (px, py) = inv.transform_point(x, y);
                [px, py]
            })
            .collect()
    }

    #[test]
    fn pyramid_values_are_rounded_up() {
        for i in 0..=10_000 {
            let v = i as f32 / 10_000.0;
            let q = quantised_up(v);
            assert!(q as f32 * LEVEL_STEP >= v, "{v} became {q}");
            assert!(
                q as f32 * LEVEL_STEP - v < 2.0 * LEVEL_STEP,
                "{v} became {q}"
            );
        }
        assert_eq!(quantised_up(0.0), 0);
        assert_eq!(quantised_up(1.0), 255);
    }

    #[test]
    fn finds_a_pose_metres_and_degrees_away() {
        let cells = room();
        let grid = LookupGrid::new(&cells, 0.05, 0.05, 7);
        let truth = Pose2::new(2.0, 1.5, 0.3);
        let points = points_from(&cells, &truth);
        // The guess is 2.1 m and 17° off.
        let initial = Pose2::new(3.5, 3.0, 0.0);
        let window = SearchWindow {
            linear: 2.5,
            angular: 0.4,
        };
        let found = best_pose(&grid, &points, &initial, &window, 0.5).expect("a match");
        assert!(found.pose.distance(&truth) < 0.06, "{:?}", found.pose);
        assert!(crate::pose::wrap_angle(found.pose.theta - truth.theta).abs() < 0.01);
        assert!(found.score > 0.8, "{}", found.score);
    }

    #[test]
    fn branch_and_bound_finds_the_brute_force_optimum() {
        let cells = room();
        let grid = LookupGrid::new(&cells, 0.05, 0.05, 5);
        let truth = Pose2::new(5.0, 1.0, -0.2);
        let points = points_from(&cells, &truth);
        let initial = Pose2::new(5.3, 1.2, -0.15);
        let window = SearchWindow {
            linear: 0.5,
            angular: 0.1,
        };
        let search = Search::new(&grid, &points, &initial, &window);
        let mut brute = f64::MIN;
        for r in 0..search.rotations.len() {
            for y in -search.half..=search.half {
                for x in -search.half..=search.half {
                    brute = brute.max(search.bound(r, 0, x, y));
                }
            }
        }
        let found = best_pose(&grid, &points, &initial, &window, 0.0).unwrap();
        assert_eq!(found.score, brute);
    }

    #[test]
    fn nothing_outside_the_window_and_a_runner_up_in_a_symmetric_room() {
        // A plain rectangle 6 m × 4 m (walls on cell centres) is symmetric under a half turn
        // about its centre (3, 2): the scan fits twice, so the runner-up scores nearly as well.
        let mut cells = Vec::new();
        for i in 0..120 {
            let t = (i as f64 + 0.5) * 0.05;
            cells.extend([(t, 0.025), (t, 3.975)]);
            if t < 4.0 {
                cells.extend([(0.025, t), (5.975, t)]);
            }
        }
        let grid = LookupGrid::new(&cells, 0.05, 0.05, 7);
        let truth = Pose2::new(2.0, 1.5, 0.1);
        let points = points_from(&cells, &truth);
        let window = SearchWindow {
            linear: 0.3,
            angular: 0.1,
        };
        // A guess 2 m off with a 0.3 m window cannot reach the truth.
        let far = Pose2::new(4.0, 1.5, 0.1);
        let miss = best_pose(&grid, &points, &far, &window, 0.9);
        assert!(miss.is_none(), "{miss:?}");
        // The half-turned pose about the centre fits as well.
        let twin = Pose2::new(
            6.0 - truth.x,
            4.0 - truth.y,
            truth.theta + std::f64::consts::PI,
        );
        let wide = SearchWindow {
            linear: 1.5,
            angular: std::f64::consts::PI,
        };
        let centre = Pose2::new(3.0, 2.0, truth.theta + std::f64::consts::FRAC_PI_2);
        let found = best_pose(&grid, &points, &centre, &wide, 0.5).unwrap();
        let near = |p: &Pose2, q: &Pose2| {
            p.distance(q) < 0.1 && crate::pose::wrap_angle(p.theta - q.theta).abs() < 0.02
        };
        assert!(
            near(&found.pose, &truth) || near(&found.pose, &twin),
            "{found:?}"
        );
        let second = runner_up(&grid, &points, &centre, &wide, &found, 0.5, (1.0, 0.5))
            .expect("the symmetric twin");
        assert!(
            near(&second.pose, &truth) || near(&second.pose, &twin),
            "{second:?}"
        );
        assert!(!near(&found.pose, &second.pose));
        assert!(
            second.score >= 0.8 * found.score,
            "{second:?} against {found:?}"
        );
    }
}
