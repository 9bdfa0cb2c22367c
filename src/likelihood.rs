//! Beam-endpoint likelihood and the scan matcher's score.
//!
//! For each used beam, its endpoint `e` in world coordinates is compared with the mean hit
//! points of the occupied cells in the `(2·kernel+1)²` window around it; a cell only counts
//! when the cell one resolution step back towards the sensor (same window offset) is not
//! occupied, which rejects the far side of thin walls. With `d` the distance to the closest
//! such mean hit point:
//! - matcher score `s = Σ exp(−d²/σ_s)` (unmatched beams add nothing),
//! - log-likelihood `ℓ = Σ −min(d, d_max)²/σ_l` (unmatched beams count as `d_max`).
//!
//! The inner loop has no transcendental function: `exp` comes from a table over `d²`, and the
//! pose's `sin`/`cos` is computed once per evaluated pose. When the grid's occupancy threshold
//! is the model's, the window's occupied cells and the free-cell check come from the tiles'
//! occupancy bitmaps ([`crate::grid`]) with a few bit operations per row (from one tile when
//! both windows lie in it, else from the one or two tiles each row crosses), and only the cells
//! that pass are read; the result is the same as reading every cell.

use crate::grid::{window_in_one_tile, Cell, OccupancyGrid, OccupancyRow, Tile, TILE_SIDE};
use crate::laser::PreparedScan;
use crate::pose::Pose2;

/// Parameters of the beam-endpoint model.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct BeamModelParams {
    /// Half-width of the search window, cells (GMapping `kernelSize`).
    pub kernel: i32,
    /// Score width σ_s, m² (GMapping `sigma`).
    pub score_sigma: f64,
    /// Likelihood width σ_l, m² (GMapping `lsigma`).
    pub likelihood_sigma: f64,
    /// Distance assigned to an unmatched beam in the log-likelihood, metres.
    pub unmatched_distance: f64,
    /// A cell is occupied when `hits/visits > occ_threshold`.
    pub occ_threshold: f32,
}

/// Result of evaluating one pose.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BeamEvaluation {
    /// Matcher score `s = Σ exp(−d²/σ_s)`.
    pub score: f64,
    /// Log-likelihood `ℓ = Σ −min(d, d_max)²/σ_l`.
    pub log_likelihood: f64,
    /// Beams that found an occupied cell.
    pub matched: usize,
}

const EXP_TABLE_SIZE: usize = 1024;

/// Hit counts below this take `1/hits` from [`RECIPROCALS`].
const RECIPROCAL_TABLE_SIZE: usize = 1024;
/// `1.0 / n as f64` for `n` in `1..RECIPROCAL_TABLE_SIZE`, divided at compile time (IEEE
/// division, so the very values the division at run time gives).
static RECIPROCALS: [f64; RECIPROCAL_TABLE_SIZE] = {
    let mut t = [0.0; RECIPROCAL_TABLE_SIZE];
    let mut n = 1;
    while n < RECIPROCAL_TABLE_SIZE {
        t[n] = 1.0 / n as f64;
        n += 1;
    }
    t
};

/// `1.0 / hits as f64`, from the table when `hits` is small.
#[inline(always)]
fn reciprocal(hits: u32) -> f64 {
    match RECIPROCALS.get(hits as usize) {
        Some(&r) if hits > 0 => r,
        _ => 1.0 / hits as f64,
    }
}

/// The beam-endpoint model with its precomputed `exp` table.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct BeamModel {
    params: BeamModelParams,
    resolution: f64,
    exp_table: Vec<f64>,
    table_scale: f64,
    d2_max: f64,
    unmatched_d2: f64,
    inv_likelihood_sigma: f64,
}

impl BeamModel {
    /// The model for a map of `resolution` metres per cell.
    pub fn new(params: BeamModelParams, resolution: f64) -> Self {
        // The farthest mean hit point a match can have: opposite corner of the window.
        let reach = (params.kernel as f64 + 1.0) * resolution;
        let d2_max = 2.0 * reach * reach * 1.0001;
        let table_scale = (EXP_TABLE_SIZE - 1) as f64 / d2_max;
        let exp_table = (0..EXP_TABLE_SIZE + 1)
            .map(|i| (-(i as f64 / table_scale) / params.score_sigma).exp())
            .collect();
        let unmatched_d2 = params.unmatched_distance * params.unmatched_distance;
        Self {
            inv_likelihood_sigma: 1.0 / params.likelihood_sigma,
            params,
            resolution,
            exp_table,
            table_scale,
            d2_max,
            unmatched_d2,
        }
    }

    /// The model's parameters.
    pub fn params(&self) -> &BeamModelParams {
        &self.params
    }

    #[inline]
    fn score_of(&self, d2: f64) -> f64 {
        let t = (d2.min(self.d2_max)) * self.table_scale;
        // `t` lies in [0, EXP_TABLE_SIZE): through i32, one truncating conversion instead of
        // the saturating one to usize.
        let i = t as i32 as usize;
        let f = t - i as f64;
        let a = self.exp_table[i];
        let b = self.exp_table[i + 1];
        a + (b - a) * f
    }

    /// Squared distance from `e` to the closest valid mean hit point in the window, if any.
    #[inline]
    fn closest_hit_d2(&self, grid: &OccupancyGrid, e: (f64, f64), free: (f64, f64)) -> Option<f64> {
        let (hx, hy) = grid.cell_index(e.0, e.1);
        let (fx, fy) = grid.cell_index(free.0, free.1);
        let k = self.params.kernel;
        let shift = (fx - hx, fy - hy);
        // The free window is the hit window moved by `shift` (at most a cell each way, as the
        // free point lies one resolution step from the endpoint), so a margin of k + 1 around
        // the hit cell holds both.
        if grid.occ_threshold() == self.params.occ_threshold && 2 * k < TILE_SIDE {
            if shift.0.abs() <= 1 && shift.1.abs() <= 1 && window_in_one_tile(hx, hy, k + 1) {
                let tile = grid.tile(hx, hy)?;
                return self.search_bitmap(tile, e, (hx, hy), shift);
            }
            return self.search_bitmap_across_tiles(grid, e, (hx, hy), (fx, fy));
        }
        if window_in_one_tile(hx, hy, k) && window_in_one_tile(fx, fy, k) {
            // Fast path: two tile look-ups for the whole window.
            let hit_tile = grid.tile(hx, hy)?;
            let free_tile = grid.tile(fx, fy);
            self.search_window(
                e,
                (hx, hy),
                (fx, fy),
                |x, y| Some(hit_tile.cell(x, y)),
                |x, y| free_tile.map(|t| t.cell(x, y)),
            )
        } else {
            self.search_window(
                e,
                (hx, hy),
                (fx, fy),
                |x, y| grid.cell(x, y),
                |x, y| grid.cell(x, y),
            )
        }
    }

    /// Squared distance (m²) from `e` to the mean hit point of `cell`, cell `(ix, iy)`.
    #[inline(always)]
    fn mean_hit_d2(&self, cell: &Cell, ix: i32, iy: i32, e: (f64, f64)) -> f64 {
        let res = self.resolution;
        let inv_hits = reciprocal(cell.hits);
        let mx = ix as f64 * res + 0.5 * res + cell.sum_dx as f64 * inv_hits;
        let my = iy as f64 * res + 0.5 * res + cell.sum_dy as f64 * inv_hits;
        (mx - e.0) * (mx - e.0) + (my - e.1) * (my - e.1)
    }

    /// [`search_window`](Self::search_window) on one tile's occupancy bitmap: the window's
    /// cells whose bit is set and whose cell moved by `shift` has its bit clear. The tile
    /// holds every cell within `kernel + 1` of `(hx, hy)`.
    #[inline(always)]
    fn search_bitmap(
        &self,
        tile: &Tile,
        e: (f64, f64),
        (hx, hy): (i32, i32),
        (sx, sy): (i32, i32),
    ) -> Option<f64> {
        let k = self.params.kernel;
        let width: OccupancyRow = (1 << (2 * k + 1)) - 1;
        // Bit 0 of a shifted row is window column −k.
        let low = (hx - k) & (OccupancyRow::BITS as i32 - 1);
        self.search_rows(
            e,
            (hx, hy),
            |dy| ((tile.occupied_row(hy + dy) >> low) & width) as u64,
            |dy| ((tile.occupied_row(hy + dy + sy) >> (low + sx)) & width) as u64,
            |ix, iy| Some(tile.cell(ix, iy)),
        )
    }

    /// [`search_bitmap`](Self::search_bitmap) for windows that cross tile borders: each row's
    /// bits come from the one or two tiles it crosses ([`OccupancyGrid::occupied_bits`]).
    #[inline(always)]
    fn search_bitmap_across_tiles(
        &self,
        grid: &OccupancyGrid,
        e: (f64, f64),
        (hx, hy): (i32, i32),
        (fx, fy): (i32, i32),
    ) -> Option<f64> {
        let k = self.params.kernel;
        self.search_rows(
            e,
            (hx, hy),
            |dy| grid.occupied_bits(hx - k, hy + dy, 2 * k + 1),
            |dy| grid.occupied_bits(fx - k, fy + dy, 2 * k + 1),
            |ix, iy| grid.cell(ix, iy),
        )
    }

    /// The bitmap searches' common loop: `occupied(dy)` gives window row `dy`'s occupied bits
    /// and `blocked(dy)` those of its free-check row (bit 0: window column −k), read only
    /// where the row has an occupied cell; `cell` reads a cell whose bit is set. The closest
    /// mean hit point among the cells occupied and not blocked.
    #[inline(always)]
    fn search_rows<'a>(
        &self,
        e: (f64, f64),
        (hx, hy): (i32, i32),
        occupied: impl Fn(i32) -> u64,
        blocked: impl Fn(i32) -> u64,
        cell: impl Fn(i32, i32) -> Option<&'a Cell>,
    ) -> Option<f64> {
        let k = self.params.kernel;
        let mut best = f64::INFINITY;
        for dy in -k..=k {
            let occupied = occupied(dy);
            if occupied == 0 {
                continue;
            }
            let mut valid = occupied & !blocked(dy);
            while valid != 0 {
                let dx = valid.trailing_zeros() as i32 - k;
                valid &= valid - 1;
                let (ix, iy) = (hx + dx, hy + dy);
                // A set bit means the tile exists.
                if let Some(c) = cell(ix, iy) {
                    best = best.min(self.mean_hit_d2(c, ix, iy, e));
                }
            }
        }
        best.is_finite().then_some(best)
    }

    #[inline(always)]
    fn search_window<'a>(
        &self,
        e: (f64, f64),
        (hx, hy): (i32, i32),
        (fx, fy): (i32, i32),
        hit_cell: impl Fn(i32, i32) -> Option<&'a Cell>,
        free_cell: impl Fn(i32, i32) -> Option<&'a Cell>,
    ) -> Option<f64> {
        let k = self.params.kernel;
        let thr = self.params.occ_threshold;
        let mut best = f64::INFINITY;
        for dy in -k..=k {
            for dx in -k..=k {
                let Some(cell) = hit_cell(hx + dx, hy + dy) else {
                    continue;
                };
                if !cell.is_occupied(thr) {
                    continue;
                }
                if free_cell(fx + dx, fy + dy).is_some_and(|c| c.is_occupied(thr)) {
                    continue;
                }
                best = best.min(self.mean_hit_d2(cell, hx + dx, hy + dy, e));
            }
        }
        best.is_finite().then_some(best)
    }

    /// Evaluates the scan with the laser at `laser_pose` (world frame).
    pub fn evaluate(
        &self,
        grid: &OccupancyGrid,
        scan: &PreparedScan,
        laser_pose: &Pose2,
    ) -> BeamEvaluation {
        let (s, c) = laser_pose.theta.sin_cos();
        let step = self.resolution;
        let mut out = BeamEvaluation::default();
        for b in &scan.likelihood_beams {
            let ex = laser_pose.x + c * b[0] - s * b[1];
            let ey = laser_pose.y + s * b[0] + c * b[1];
            let ux = c * b[2] - s * b[3];
            let uy = s * b[2] + c * b[3];
            match self.closest_hit_d2(grid, (ex, ey), (ex - step * ux, ey - step * uy)) {
                Some(d2) => {
                    out.score += self.score_of(d2);
                    out.log_likelihood -= d2.min(self.unmatched_d2) * self.inv_likelihood_sigma;
                    out.matched += 1;
                }
                None => out.log_likelihood -= self.unmatched_d2 * self.inv_likelihood_sigma,
            }
        }
        out
    }
}

/// Scores the scan with the robot at `robot` (the laser at `robot ⊕ laser_offset`).
#[inline]
pub fn evaluate_robot_pose(
    model: &BeamModel,
    grid: &OccupancyGrid,
    scan: &PreparedScan,
    laser_offset: &Pose2,
    robot: &Pose2,
) -> BeamEvaluation {
    model.evaluate(grid, scan, &robot.compose(laser_offset))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laser::LaserGeometry;

    fn model() -> BeamModel {
        BeamModel::new(
            BeamModelParams {
                kernel: 1,
                score_sigma: 0.05,
                likelihood_sigma: 0.075,
                unmatched_distance: 0.1,
                occ_threshold: 0.25,
            },
            0.05,
        )
    }

    #[test]
    fn reciprocal_is_the_division() {
        for n in 0..3 * RECIPROCAL_TABLE_SIZE as u32 {
            assert_eq!(reciprocal(n).to_bits(), (1.0 / n as f64).to_bits(), "{n}");
        }
        assert_eq!(reciprocal(u32::MAX), 1.0 / u32::MAX as f64);
    }

    #[test]
    fn exp_table_matches_exp() {
        let m = model();
        for i in 0..500 {
            let d2 = i as f64 * 0.02 / 500.0;
            assert!((m.score_of(d2) - (-d2 / 0.05).exp()).abs() < 1e-6);
        }
    }

    #[test]
    fn single_wall_point_distance_by_hand() {
        // One hit at (1.02, 0.01) seen from the origin; evaluate a beam ending at (1.0, 0.0).
        let mut g = OccupancyGrid::new(0.05, 0.25);
        g.trace_beam((0.0, 0.01), (1.02, 0.01), true);
        let laser = LaserGeometry::new(0.0, 0.1, 1, 0.0, 10.0, Pose2::IDENTITY).unwrap();
        let scan = PreparedScan::new(&laser, &[1.0], 10.0, 0, false);
        let m = model();
        let ev = m.evaluate(&g, &scan, &Pose2::IDENTITY);
        let d2 = 0.02f64 * 0.02 + 0.01 * 0.01;
        assert_eq!(ev.matched, 1);
        assert!((ev.score - (-d2 / 0.05).exp()).abs() < 1e-6);
        assert!((ev.log_likelihood + d2 / 0.075).abs() < 1e-6);
        // Far away from anything: unmatched, capped penalty.
        let ev = m.evaluate(&g, &scan, &Pose2::new(0.0, 3.0, 0.0));
        assert_eq!(ev.matched, 0);
        assert_eq!(ev.score, 0.0);
        assert!((ev.log_likelihood + 0.01 / 0.075).abs() < 1e-12);
    }

    /// The room mapped from a few poses into a grid occupied above `occ_threshold`, and a
    /// scan of it.
    fn mapped_room(occ_threshold: f32) -> (OccupancyGrid, PreparedScan) {
        use crate::map_update::integrate_scan;
        use crate::synthetic::{laser360, Room};
        let room = Room::new();
        let laser = laser360();
        let mut grid = OccupancyGrid::new(0.05, occ_threshold);
        for p in [
            Pose2::new(3.0, 2.0, 0.0),
            Pose2::new(3.5, 2.2, 0.5),
            Pose2::new(2.5, 2.6, -0.4),
            Pose2::new(1.5, 1.4, 2.0),
        ] {
            let scan = PreparedScan::new(&laser, &room.scan(&laser, &p), 8.0, 0, false);
            integrate_scan(&mut grid, &scan, &p);
        }
        let truth = Pose2::new(3.1, 2.05, 0.2);
        let scan = PreparedScan::new(&laser, &room.scan(&laser, &truth), 8.0, 0, false);
        (grid, scan)
    }

    #[test]
    fn the_bitmap_search_gives_what_reading_every_cell_gives() {
        // The same scans in two grids: one keeps its bitmap at the model's threshold (the
        // bitmap search), the other at another one (the model then reads every cell).
        let (bitmap, scan) = mapped_room(0.25);
        let (cells, _) = mapped_room(0.3);
        // 15: every window crosses tiles; 16: wider than a tile, so every cell is read.
        for kernel in [0, 1, 2, 3, 15, 16] {
            let m = BeamModel::new(
                BeamModelParams {
                    kernel,
                    ..model().params().clone()
                },
                0.05,
            );
            let mut matched = 0;
            for i in 0..400 {
                let t = i as f64;
                let pose = Pose2::new(
                    3.1 + 0.3 * (t * 0.37).sin(),
                    2.05 + 0.3 * (t * 0.53).cos(),
                    0.2 + 0.2 * (t * 0.71).sin(),
                );
                let a = m.evaluate(&bitmap, &scan, &pose);
                let b = m.evaluate(&cells, &scan, &pose);
                assert_eq!(a, b, "kernel {kernel}, pose {pose:?}");
                matched += a.matched;
            }
            assert!(
                matched > 400 * 10,
                "kernel {kernel}: {matched} beams matched"
            );
        }
    }

    #[test]
    fn far_side_of_a_wall_is_rejected() {
        // A wall two cells thick seen from the left; a beam from the right that ends on it
        // must not match the left face, whose free check (one step back) is inside the wall.
        let mut g = OccupancyGrid::new(0.05, 0.25);
        for i in 0..20 {
            let y = -0.5 + i as f64 * 0.05;
            g.trace_beam((0.0, y), (1.001, y), true);
            g.trace_beam((0.0, y), (1.051, y), true);
        }
        let laser =
            LaserGeometry::new(std::f64::consts::PI, 0.1, 1, 0.0, 10.0, Pose2::IDENTITY).unwrap();
        let scan = PreparedScan::new(&laser, &[0.999], 10.0, 0, false);
        let from_right = Pose2::new(2.0, 0.0, 0.0);
        let ev = model().evaluate(&g, &scan, &from_right);
        // beam ends at x = 1.001: the left-face cells have occupied cells on the sensor side.
        assert_eq!(ev.matched, 1);
        let d2 = ev.log_likelihood * -0.075;
        assert!(d2.sqrt() > 0.02, "matched the far face, d = {}", d2.sqrt());
    }
}
