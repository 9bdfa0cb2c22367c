//! Occupancy grid in square tiles held by `Arc` and copied on write, growing in every direction.
//!
//! Cells are addressed by global integer indices: cell `(ix, iy)` covers
//! `[ix·δ, (ix+1)·δ) × [iy·δ, (iy+1)·δ)` metres, with δ the resolution. Every cell keeps the
//! number of beams that ended in it (`hits`), that crossed or ended in it (`visits`), and the
//! sum of its hit points (relative to the cell centre), so the likelihood can use the mean hit
//! point instead of the centre. Cloning a grid copies only the tile pointers: particles that
//! descend from one parent share its tiles until one of them writes to a tile.
//!
//! A grid has one occupancy threshold (a cell is occupied when `hits/visits` exceeds it), and
//! each tile keeps a bitmap of its occupied cells at that threshold, one `u32` per row, brought
//! up to date with every write. The likelihood's window search reads a window's occupancy from
//! it with a few bit operations instead of reading every cell.

use std::sync::Arc;

mod saved;
pub use saved::SavedGrids;

/// log2 of the tile side in cells.
pub const TILE_BITS: i32 = 5;
/// Tile side, cells.
pub const TILE_SIDE: i32 = 1 << TILE_BITS;
const TILE_MASK: i32 = TILE_SIDE - 1;
const TILE_CELLS: usize = (TILE_SIDE * TILE_SIDE) as usize;
/// One row of a tile's occupancy bitmap: bit `x` is cell `x` of the row.
pub type OccupancyRow = u32;
const _: () = assert!(OccupancyRow::BITS as i32 == TILE_SIDE);
/// The most tiles one grid's rectangle may hold: 2²² pointers (32 MiB per particle), about
/// 3.3 km × 3.3 km at 0.05 m resolution, or a 100 km × 107 m strip.
pub const MAX_TILES: u64 = 1 << 22;
/// Cell indices stay within ±2³⁰, so that index arithmetic cannot overflow `i32`.
pub const MAX_CELL_INDEX: f64 = (1u64 << 30) as f64;

/// One grid cell's statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[repr(C)]
pub struct Cell {
    /// Beams that ended in this cell.
    pub hits: u32,
    /// Beams that crossed or ended in this cell.
    pub visits: u32,
    /// Sum of hit points minus the cell centre, metres (x).
    pub sum_dx: f32,
    /// Sum of hit points minus the cell centre, metres (y).
    pub sum_dy: f32,
}

impl Cell {
    /// Whether the cell is occupied: `hits / visits > threshold`.
    #[inline]
    pub fn is_occupied(&self, threshold: f32) -> bool {
        self.visits > 0 && self.hits as f32 > threshold * self.visits as f32
    }

    /// Occupancy probability `hits / visits`, `None` when never observed.
    #[inline]
    pub fn probability(&self) -> Option<f32> {
        (self.visits > 0).then(|| self.hits as f32 / self.visits as f32)
    }
}

#[derive(Clone)]
/// A square block of cells, shared copy-on-write between particles' grids.
pub struct Tile {
    cells: [Cell; TILE_CELLS],
    /// Row `ly`'s bit `lx` is set when local cell `(lx, ly)` is occupied at the grid's
    /// threshold.
    occupied: [OccupancyRow; TILE_SIDE as usize],
}

impl Tile {
    /// The cell with global indices `(ix, iy)`, which must lie in this tile.
    #[inline]
    pub fn cell(&self, ix: i32, iy: i32) -> &Cell {
        &self.cells[local_index(ix, iy)]
    }

    /// The occupancy bitmap of the row holding global row `iy` (bit `ix & (TILE_SIDE − 1)`
    /// is cell `ix`).
    #[inline]
    pub fn occupied_row(&self, iy: i32) -> OccupancyRow {
        self.occupied[(iy & TILE_MASK) as usize]
    }

    fn empty() -> Arc<Tile> {
        Arc::new(Tile {
            cells: [Cell::default(); TILE_CELLS],
            occupied: [0; TILE_SIDE as usize],
        })
    }

    /// Brings cell `i`'s bit of the bitmap up to date.
    #[inline]
    fn refresh(&mut self, i: usize, threshold: f32) {
        let bit: OccupancyRow = 1 << (i & TILE_MASK as usize);
        let row = &mut self.occupied[i >> TILE_BITS];
        if self.cells[i].is_occupied(threshold) {
            *row |= bit;
        } else {
            *row &= !bit;
        }
    }
}

/// `floor` for values well inside the i32 range, without a libm call.
#[inline]
fn floor_to_i32(v: f64) -> i32 {
    let i = v as i32;
    if (i as f64) > v {
        i - 1
    } else {
        i
    }
}

/// Whether cell `(ix, iy)` and its neighbours up to `margin` cells away lie in one tile.
#[inline]
pub fn window_in_one_tile(ix: i32, iy: i32, margin: i32) -> bool {
    let lx = ix & TILE_MASK;
    let ly = iy & TILE_MASK;
    lx >= margin && lx < TILE_SIDE - margin && ly >= margin && ly < TILE_SIDE - margin
}

#[inline]
fn local_index(ix: i32, iy: i32) -> usize {
    (((iy & TILE_MASK) << TILE_BITS) | (ix & TILE_MASK)) as usize
}

/// Inclusive rectangle of cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellRect {
    /// Lowest cell column.
    pub min_x: i32,
    /// Lowest cell row.
    pub min_y: i32,
    /// Highest cell column (included).
    pub max_x: i32,
    /// Highest cell row (included).
    pub max_y: i32,
}

impl CellRect {
    /// Cells along x.
    pub fn width(&self) -> usize {
        (self.max_x - self.min_x + 1) as usize
    }
    /// Cells along y.
    pub fn height(&self) -> usize {
        (self.max_y - self.min_y + 1) as usize
    }
}

/// The tiled occupancy grid.
#[derive(Clone)]
pub struct OccupancyGrid {
    resolution: f64,
    inv_resolution: f64,
    occ_threshold: f32,
    // Tile rectangle: tiles (tx0..tx0+tw, ty0..ty0+th), row-major by ty.
    tx0: i32,
    ty0: i32,
    tw: i32,
    th: i32,
    tiles: Vec<Option<Arc<Tile>>>,
}

impl OccupancyGrid {
    /// An empty grid of the given resolution (metres per cell, > 0) whose tiles keep the
    /// bitmap of the cells occupied at `occ_threshold`.
    pub fn new(resolution: f64, occ_threshold: f32) -> Self {
        assert!(resolution > 0.0 && resolution.is_finite());
        Self {
            resolution,
            inv_resolution: 1.0 / resolution,
            occ_threshold,
            tx0: 0,
            ty0: 0,
            tw: 0,
            th: 0,
            tiles: Vec::new(),
        }
    }

    /// Metres per cell.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The threshold of the tiles' occupancy bitmaps.
    pub fn occ_threshold(&self) -> f32 {
        self.occ_threshold
    }

    /// The cell holding a world point (metres).
    #[inline]
    pub fn cell_index(&self, x: f64, y: f64) -> (i32, i32) {
        (
            floor_to_i32(x * self.inv_resolution),
            floor_to_i32(y * self.inv_resolution),
        )
    }

    /// Centre of a cell, metres.
    #[inline]
    pub fn cell_center(&self, ix: i32, iy: i32) -> (f64, f64) {
        (
            (ix as f64 + 0.5) * self.resolution,
            (iy as f64 + 0.5) * self.resolution,
        )
    }

    #[inline]
    fn tile_slot(&self, ix: i32, iy: i32) -> Option<usize> {
        let tx = (ix >> TILE_BITS) - self.tx0;
        let ty = (iy >> TILE_BITS) - self.ty0;
        if tx < 0 || ty < 0 || tx >= self.tw || ty >= self.th {
            None
        } else {
            Some((ty * self.tw + tx) as usize)
        }
    }

    /// The cell's statistics, `None` when its tile was never written.
    #[inline]
    pub fn cell(&self, ix: i32, iy: i32) -> Option<&Cell> {
        let slot = self.tile_slot(ix, iy)?;
        self.tiles[slot]
            .as_deref()
            .map(|t| &t.cells[local_index(ix, iy)])
    }

    /// The tile holding cell `(ix, iy)`, `None` when never written.
    #[inline]
    pub fn tile(&self, ix: i32, iy: i32) -> Option<&Tile> {
        let slot = self.tile_slot(ix, iy)?;
        self.tiles[slot].as_deref()
    }

    /// The occupancy bits of the `width` cells `ix0 .. ix0 + width` of row `iy` (bit 0 is
    /// cell `ix0`), read from the bitmaps of the one or two tiles the run crosses; a tile
    /// never written contributes zeros. `width` is at most [`TILE_SIDE`].
    #[inline]
    pub fn occupied_bits(&self, ix0: i32, iy: i32, width: i32) -> u64 {
        debug_assert!((1..=TILE_SIDE).contains(&width));
        let row_of = |ix: i32| -> u64 {
            self.tile(ix, iy)
                .map_or(0, |t| t.occupied[(iy & TILE_MASK) as usize] as u64)
        };
        let low = ix0 & TILE_MASK;
        let mut bits = row_of(ix0) >> low;
        if low + width > TILE_SIDE {
            bits |= row_of(ix0 + width - 1) << (TILE_SIDE - low);
        }
        bits & ((1u64 << width) - 1)
    }

    /// The tile rectangle `(tx0, ty0, width, height)` that [`ensure_covers`](Self::ensure_covers)
    /// would make to cover `rect`, or `None` when the current one already does. Computed in
    /// `i64`, so even a rectangle the grid could never hold gives an answer.
    fn grown_tiles(&self, rect: CellRect) -> Option<(i64, i64, i64, i64)> {
        let bits = TILE_BITS as u32;
        let (ntx0, nty0) = ((rect.min_x >> bits) as i64, (rect.min_y >> bits) as i64);
        let (ntx1, nty1) = ((rect.max_x >> bits) as i64, (rect.max_y >> bits) as i64);
        let (tx0, ty0, tw, th) = (
            self.tx0 as i64,
            self.ty0 as i64,
            self.tw as i64,
            self.th as i64,
        );
        if tw > 0 && ntx0 >= tx0 && nty0 >= ty0 && ntx1 < tx0 + tw && nty1 < ty0 + th {
            return None;
        }
        let (ax0, ay0, ax1, ay1) = if tw == 0 {
            (ntx0, nty0, ntx1, nty1)
        } else {
            // Grow with some slack so a robot driving along does not regrow every scan.
            let slack_x = (tw / 4).max(1);
            let slack_y = (th / 4).max(1);
            (
                if ntx0 < tx0 { ntx0 - slack_x } else { tx0 },
                if nty0 < ty0 { nty0 - slack_y } else { ty0 },
                if ntx1 >= tx0 + tw {
                    ntx1 + slack_x
                } else {
                    tx0 + tw - 1
                },
                if nty1 >= ty0 + th {
                    nty1 + slack_y
                } else {
                    ty0 + th - 1
                },
            )
        };
        Some((ax0, ay0, ax1 - ax0 + 1, ay1 - ay0 + 1))
    }

    /// Number of tiles the grid's rectangle would hold after covering `rect`.
    pub fn tiles_after_covering(&self, rect: CellRect) -> u64 {
        match self.grown_tiles(rect) {
            Some((_, _, w, h)) => (w as u64).saturating_mul(h as u64),
            None => self.tiles.len() as u64,
        }
    }

    /// Grows the tile rectangle (pointers only) so that it covers the cell rectangle.
    /// The caller keeps the result within [`MAX_TILES`] (the filter checks every step).
    pub fn ensure_covers(&mut self, rect: CellRect) {
        let Some((ax0, ay0, nw, nh)) = self.grown_tiles(rect) else {
            return;
        };
        let (ax0, ay0, nw, nh) = (ax0 as i32, ay0 as i32, nw as i32, nh as i32);
        let mut tiles = vec![None; (nw * nh) as usize];
        for ty in 0..self.th {
            for tx in 0..self.tw {
                let old = (ty * self.tw + tx) as usize;
                let new = ((ty + self.ty0 - ay0) * nw + (tx + self.tx0 - ax0)) as usize;
                tiles[new] = self.tiles[old].take();
            }
        }
        self.tx0 = ax0;
        self.ty0 = ay0;
        self.tw = nw;
        self.th = nh;
        self.tiles = tiles;
    }

    /// Mutable access to the tile of a cell, copying it first if another grid shares it.
    /// The cell must lie inside the rectangle made by [`ensure_covers`](Self::ensure_covers).
    #[inline]
    fn tile_mut(&mut self, ix: i32, iy: i32) -> &mut Tile {
        let slot = self
            .tile_slot(ix, iy)
            .expect("tile_mut outside the covered rectangle");
        Arc::make_mut(self.tiles[slot].get_or_insert_with(Tile::empty))
    }

    /// Records one beam from `sensor` (world, metres) to `end`: every cell on the way gets a
    /// visit; when `hit`, the end cell also gets a hit and the end point is added to its sum.
    pub fn trace_beam(&mut self, sensor: (f64, f64), end: (f64, f64), hit: bool) {
        let (x0, y0) = self.cell_index(sensor.0, sensor.1);
        let (x1, y1) = self.cell_index(end.0, end.1);
        self.ensure_covers(CellRect {
            min_x: x0.min(x1),
            min_y: y0.min(y1),
            max_x: x0.max(x1),
            max_y: y0.max(y1),
        });
        self.trace_covered(x0, y0, x1, y1);
        let c = self.cell_center(x1, y1);
        let threshold = self.occ_threshold;
        let tile = self.tile_mut(x1, y1);
        let i = local_index(x1, y1);
        let cell = &mut tile.cells[i];
        cell.visits += 1;
        if hit {
            cell.hits += 1;
            cell.sum_dx += (end.0 - c.0) as f32;
            cell.sum_dy += (end.1 - c.1) as f32;
        }
        tile.refresh(i, threshold);
    }

    /// Bresenham from (x0,y0) to (x1,y1), visits on all cells but the last. The tile is
    /// looked up (and copied if shared) once per run of cells inside it, not once per cell.
    fn trace_covered(&mut self, x0: i32, y0: i32, x1: i32, y1: i32) {
        let dx = (x1 - x0).abs();
        let dy = -(y1 - y0).abs();
        let sx = if x0 < x1 { 1 } else { -1 };
        let sy = if y0 < y1 { 1 } else { -1 };
        let mut err = dx + dy;
        let (mut x, mut y) = (x0, y0);
        let threshold = self.occ_threshold;
        while x != x1 || y != y1 {
            let (tx, ty) = (x >> TILE_BITS, y >> TILE_BITS);
            let slot = self
                .tile_slot(x, y)
                .expect("trace outside the covered rectangle");
            let tile = Arc::make_mut(self.tiles[slot].get_or_insert_with(Tile::empty));
            while (x != x1 || y != y1) && x >> TILE_BITS == tx && y >> TILE_BITS == ty {
                let i = local_index(x, y);
                tile.cells[i].visits += 1;
                tile.refresh(i, threshold);
                let e2 = 2 * err;
                if e2 >= dy {
                    err += dy;
                    x += sx;
                }
                if e2 <= dx {
                    err += dx;
                    y += sy;
                }
            }
        }
    }

    /// Rectangle of all cells that were ever visited, `None` for an empty map.
    pub fn visited_bounds(&self) -> Option<CellRect> {
        let mut r: Option<CellRect> = None;
        for ty in 0..self.th {
            for tx in 0..self.tw {
                let Some(tile) = self.tiles[(ty * self.tw + tx) as usize].as_deref() else {
                    continue;
                };
                for (i, c) in tile.cells.iter().enumerate() {
                    if c.visits == 0 {
                        continue;
                    }
                    let ix = ((tx + self.tx0) << TILE_BITS) + (i as i32 & TILE_MASK);
                    let iy = ((ty + self.ty0) << TILE_BITS) + (i as i32 >> TILE_BITS);
                    r = Some(match r {
                        None => CellRect {
                            min_x: ix,
                            min_y: iy,
                            max_x: ix,
                            max_y: iy,
                        },
                        Some(b) => CellRect {
                            min_x: b.min_x.min(ix),
                            min_y: b.min_y.min(iy),
                            max_x: b.max_x.max(ix),
                            max_y: b.max_y.max(iy),
                        },
                    });
                }
            }
        }
        r
    }

    /// Calls `f(column, row, cell)` for every cell of `rect` (row 0 = lowest y).
    pub fn for_each_in(&self, rect: CellRect, mut f: impl FnMut(usize, usize, Option<&Cell>)) {
        for iy in rect.min_y..=rect.max_y {
            for ix in rect.min_x..=rect.max_x {
                f(
                    (ix - rect.min_x) as usize,
                    (iy - rect.min_y) as usize,
                    self.cell(ix, iy),
                );
            }
        }
    }

    /// ROS occupancy values over `rect`, row-major, row 0 at the lowest y: −1 unknown,
    /// 100 occupied (`hits/visits > occ_threshold`), 0 free — what slam_gmapping publishes.
    pub fn ros_values(&self, rect: CellRect, occ_threshold: f32) -> Vec<i8> {
        let w = rect.width();
        let mut out = vec![-1i8; w * rect.height()];
        self.for_each_in(rect, |c, r, cell| {
            if let Some(cell) = cell.filter(|c| c.visits > 0) {
                out[r * w + c] = if cell.is_occupied(occ_threshold) {
                    100
                } else {
                    0
                };
            }
        });
        out
    }

    /// Occupancy probabilities `hits/visits` over `rect` (NaN where unknown), row 0 lowest y.
    pub fn probabilities(&self, rect: CellRect) -> Vec<f32> {
        let w = rect.width();
        let mut out = vec![f32::NAN; w * rect.height()];
        self.for_each_in(rect, |c, r, cell| {
            if let Some(p) = cell.and_then(Cell::probability) {
                out[r * w + c] = p;
            }
        });
        out
    }

    /// Whether this grid and `other` hold the very same tile (not a copy) for a cell.
    pub fn shares_tile_with(&self, other: &OccupancyGrid, ix: i32, iy: i32) -> bool {
        match (self.tile_slot(ix, iy), other.tile_slot(ix, iy)) {
            (Some(a), Some(b)) => match (&self.tiles[a], &other.tiles[b]) {
                (Some(ta), Some(tb)) => Arc::ptr_eq(ta, tb),
                _ => false,
            },
            _ => false,
        }
    }

    /// Allocated tiles (shared ones counted once per grid).
    pub fn tile_count(&self) -> usize {
        self.tiles.iter().filter(|t| t.is_some()).count()
    }

    /// Addresses of the allocated tiles, to count unique tiles over many grids.
    pub fn tile_addresses(&self) -> impl Iterator<Item = usize> + '_ {
        self.tiles.iter().flatten().map(|t| Arc::as_ptr(t) as usize)
    }

    /// Bytes held by one tile.
    pub const TILE_BYTES: usize = std::mem::size_of::<Tile>();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_marks_cells_and_mean_hit() {
        let mut g = OccupancyGrid::new(0.1, 0.25);
        g.trace_beam((0.05, 0.05), (1.03, 0.05), true);
        // cells 0..9 visited, cell 10 hit.
        for ix in 0..10 {
            let c = g.cell(ix, 0).unwrap();
            assert_eq!((c.hits, c.visits), (0, 1), "cell {ix}");
        }
        let end = g.cell(10, 0).unwrap();
        assert_eq!((end.hits, end.visits), (1, 1));
        assert!((end.sum_dx as f64 - (1.03 - 1.05)).abs() < 1e-6);
        assert!(g.cell(11, 0).unwrap().visits == 0);
    }

    #[test]
    fn grows_in_every_direction() {
        let mut g = OccupancyGrid::new(0.05, 0.25);
        for &(x, y) in &[(10.0, 10.0), (-10.0, 10.0), (-10.0, -10.0), (10.0, -10.0)] {
            g.trace_beam((0.0, 0.0), (x, y), true);
        }
        for &(x, y) in &[(10.0, 10.0), (-10.0, 10.0), (-10.0, -10.0), (10.0, -10.0)] {
            let (ix, iy) = g.cell_index(x, y);
            assert_eq!(g.cell(ix, iy).unwrap().hits, 1);
        }
        let b = g.visited_bounds().unwrap();
        assert_eq!(g.cell_index(-10.0, -10.0), (b.min_x, b.min_y));
        assert_eq!(g.cell_index(10.0, 10.0), (b.max_x, b.max_y));
    }

    #[test]
    fn copy_on_write_leaves_original_and_shares_untouched_tiles() {
        let mut a = OccupancyGrid::new(0.05, 0.25);
        a.trace_beam((0.0, 0.0), (5.0, 0.0), true); // along +x
        a.trace_beam((0.0, 0.0), (0.0, 5.0), true); // along +y
        let before: Vec<i8> = a.ros_values(a.visited_bounds().unwrap(), 0.25);
        let mut b = a.clone();
        // b writes only near the +x end.
        b.trace_beam((4.0, 0.01), (4.9, 0.01), true);
        assert_eq!(a.ros_values(a.visited_bounds().unwrap(), 0.25), before);
        let (ex, ey) = a.cell_index(4.9, 0.01);
        assert!(
            !a.shares_tile_with(&b, ex, ey),
            "written tile must be copied"
        );
        assert_ne!(a.cell(ex, ey).unwrap(), b.cell(ex, ey).unwrap());
        let (ux, uy) = a.cell_index(0.0, 5.0);
        assert!(
            a.shares_tile_with(&b, ux, uy),
            "untouched tile must stay shared"
        );
    }

    #[test]
    fn ros_values_thresholds() {
        let mut g = OccupancyGrid::new(1.0, 0.25);
        g.trace_beam((0.5, 0.5), (2.5, 0.5), true);
        let r = CellRect {
            min_x: 0,
            min_y: 0,
            max_x: 3,
            max_y: 0,
        };
        assert_eq!(g.ros_values(r, 0.25), vec![0, 0, 100, -1]);
        let p = g.probabilities(r);
        assert_eq!(&p[..3], &[0.0, 0.0, 1.0]);
        assert!(p[3].is_nan());
    }

    #[test]
    fn tiles_after_covering_predicts_growth_without_growing() {
        let mut g = OccupancyGrid::new(0.05, 0.25);
        let r = |x0, y0, x1, y1| CellRect {
            min_x: x0,
            min_y: y0,
            max_x: x1,
            max_y: y1,
        };
        // Empty grid: exactly the tiles of the rectangle (cells 0..=63 are two tiles wide).
        assert_eq!(g.tiles_after_covering(r(0, 0, 63, 31)), 2);
        g.ensure_covers(r(0, 0, 63, 31));
        // Inside the covered rectangle: no growth, the current slot count.
        assert_eq!(g.tiles_after_covering(r(1, 1, 60, 30)), 2);
        // One tile further right: 3 tiles plus a slack of max(2/4, 1) = 1, in one row.
        let grown = r(0, 0, 64 + 5, 31);
        assert_eq!(g.tiles_after_covering(grown), 4);
        g.ensure_covers(grown);
        assert_eq!(g.tiles_after_covering(r(0, 0, 0, 0)), 4);
        // Far away it answers without allocating: 2^30 cells is 2^25 tiles per side.
        let huge = g.tiles_after_covering(r(0, 0, 1 << 30, 1 << 30));
        assert!(huge > MAX_TILES, "{huge}");
        assert_eq!(g.tiles_after_covering(r(0, 0, 0, 0)), 4);
    }
}
