//! Ground truth for map evaluation: the world rasterised into an occupancy grid.
//!
//! # Cell classes
//! - **occupied** (100): the closed cell square intersects a surface (touching counts) (a polygon edge, a segment
//!   or a circle outline) — exactly the cells a perfect laser map can mark;
//! - **free** (0): not occupied and 4-connected through non-occupied cells to the spawn cell,
//!   i.e. the open space around the spawn (for an open world such as `turtlebot3_house`, whose
//!   front yard is open, this reaches the grid border);
//! - **unknown** (−1): everything else — the inside of solid obstacles and space sealed off
//!   from the spawn.
//!
//! The grid covers the world's bounds plus a margin; row 0 is the lowest y, as in ROS.

use crate::error::SimError;
use crate::world::{Surface, World};

/// Value of an occupied cell (ROS convention).
pub const OCCUPIED: i8 = 100;
/// Value of a free cell.
pub const FREE: i8 = 0;
/// Value of an unknown cell.
pub const UNKNOWN: i8 = -1;

/// A rasterised true occupancy grid.
#[derive(Clone, Debug, PartialEq)]
pub struct TrueGrid {
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Cell side, metres.
    pub resolution: f64,
    /// World position of the outer corner of cell (0, 0) (its lowest x and y), metres.
    pub origin: [f64; 2],
    /// Row-major cells, `data[row * width + col]`, row 0 at the lowest y: [`OCCUPIED`],
    /// [`FREE`] or [`UNKNOWN`].
    pub data: Vec<i8>,
}

impl TrueGrid {
    /// Rasterises `world` at `resolution` metres per cell with `margin` metres around its bounds.
    pub fn rasterize(world: &World, resolution: f64, margin: f64) -> Result<Self, SimError> {
        if !(resolution.is_finite() && resolution > 0.0 && resolution <= 1.0) {
            return Err(SimError::InvalidParameter(format!(
                "grid resolution must be in (0, 1] metres, got {resolution}"
            )));
        }
        if !(margin.is_finite() && margin >= 0.0) {
            return Err(SimError::InvalidParameter(format!(
                "grid margin must be >= 0 metres, got {margin}"
            )));
        }
        let (lo, hi) = world.bounds();
        let origin = [lo[0] - margin, lo[1] - margin];
        // In f64 first: a huge count must not wrap when cast to usize.
        let w = (((hi[0] + margin) - origin[0]) / resolution).ceil() + 1.0;
        let h = (((hi[1] + margin) - origin[1]) / resolution).ceil() + 1.0;
        let cells = w * h;
        if cells.is_nan() || cells > 4e8 {
            let count = |v: f64| {
                if v < 1e9 {
                    format!("{v:.0}")
                } else {
                    format!("{v:.2e}")
                }
            };
            return Err(SimError::InvalidParameter(format!(
                "a {} x {} grid is too large; use a coarser resolution or a smaller margin",
                count(w),
                count(h)
            )));
        }
        let (width, height) = (w as usize, h as usize);
        let mut grid = Self {
            width,
            height,
            resolution,
            origin,
            data: vec![UNKNOWN; width * height],
        };
        for surface in world.surfaces() {
            grid.mark_surface(surface);
        }
        let spawn = world.spawn();
        if let Some(start) = grid.cell_of([spawn.x, spawn.y]) {
            grid.flood_free(start);
        }
        Ok(grid)
    }

    /// The `(col, row)` of the cell containing `p`, if inside the grid.
    pub fn cell_of(&self, p: [f64; 2]) -> Option<(usize, usize)> {
        let c = ((p[0] - self.origin[0]) / self.resolution).floor();
        let r = ((p[1] - self.origin[1]) / self.resolution).floor();
        (c >= 0.0 && r >= 0.0 && (c as usize) < self.width && (r as usize) < self.height)
            .then_some((c as usize, r as usize))
    }

    /// The value of cell `(col, row)`.
    pub fn get(&self, col: usize, row: usize) -> i8 {
        self.data[row * self.width + col]
    }

    /// The closed square of a cell, grown by 1 nm so that a surface lying exactly on a cell
    /// border (common with round coordinates) marks the cells on both sides despite rounding.
    fn cell_box(&self, col: usize, row: usize) -> ([f64; 2], [f64; 2]) {
        const GROW: f64 = 1e-9;
        let x0 = self.origin[0] + col as f64 * self.resolution;
        let y0 = self.origin[1] + row as f64 * self.resolution;
        (
            [x0 - GROW, y0 - GROW],
            [x0 + self.resolution + GROW, y0 + self.resolution + GROW],
        )
    }

    /// Cells whose squares may touch the box `[lo, hi]`.
    fn cell_range(&self, lo: [f64; 2], hi: [f64; 2]) -> (usize, usize, usize, usize) {
        let clamp_floor = |v: f64, n: usize| (v.floor().max(0.0) as usize).min(n - 1);
        let c0 = clamp_floor((lo[0] - self.origin[0]) / self.resolution, self.width);
        let c1 = clamp_floor((hi[0] - self.origin[0]) / self.resolution, self.width);
        let r0 = clamp_floor((lo[1] - self.origin[1]) / self.resolution, self.height);
        let r1 = clamp_floor((hi[1] - self.origin[1]) / self.resolution, self.height);
        (c0, c1, r0, r1)
    }

    fn mark_surface(&mut self, surface: &Surface) {
        let (lo, hi) = match *surface {
            Surface::Segment { a, b } => (
                [a[0].min(b[0]), a[1].min(b[1])],
                [a[0].max(b[0]), a[1].max(b[1])],
            ),
            Surface::Circle { center, radius } => (
                [center[0] - radius, center[1] - radius],
                [center[0] + radius, center[1] + radius],
            ),
        };
        let (c0, c1, r0, r1) = self.cell_range(lo, hi);
        for row in r0..=r1 {
            for col in c0..=c1 {
                let (blo, bhi) = self.cell_box(col, row);
                let touches = match *surface {
                    Surface::Segment { a, b } => segment_hits_box(a, b, blo, bhi),
                    Surface::Circle { center, radius } => {
                        circle_outline_hits_box(center, radius, blo, bhi)
                    }
                };
                if touches {
                    self.data[row * self.width + col] = OCCUPIED;
                }
            }
        }
    }

    fn flood_free(&mut self, start: (usize, usize)) {
        let idx = |c: usize, r: usize| r * self.width + c;
        if self.data[idx(start.0, start.1)] != UNKNOWN {
            return;
        }
        let mut stack = vec![start];
        self.data[idx(start.0, start.1)] = FREE;
        while let Some((c, r)) = stack.pop() {
            let mut visit = |c: usize, r: usize, data: &mut Vec<i8>| {
                let i = r * self.width + c;
                if data[i] == UNKNOWN {
                    data[i] = FREE;
                    stack.push((c, r));
                }
            };
            if c > 0 {
                visit(c - 1, r, &mut self.data);
            }
            if c + 1 < self.width {
                visit(c + 1, r, &mut self.data);
            }
            if r > 0 {
                visit(c, r - 1, &mut self.data);
            }
            if r + 1 < self.height {
                visit(c, r + 1, &mut self.data);
            }
        }
    }
}

/// Whether the segment `a`–`b` touches the closed box `[lo, hi]` (Liang–Barsky clipping).
fn segment_hits_box(a: [f64; 2], b: [f64; 2], lo: [f64; 2], hi: [f64; 2]) -> bool {
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for k in 0..2 {
        let d = b[k] - a[k];
        if d == 0.0 {
            if a[k] < lo[k] || a[k] > hi[k] {
                return false;
            }
        } else {
            let (mut ta, mut tb) = ((lo[k] - a[k]) / d, (hi[k] - a[k]) / d);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

/// Whether the circle outline touches the closed box: the nearest point of the box is within
/// the radius and the farthest corner is not.
fn circle_outline_hits_box(c: [f64; 2], radius: f64, lo: [f64; 2], hi: [f64; 2]) -> bool {
    let nx = c[0].clamp(lo[0], hi[0]) - c[0];
    let ny = c[1].clamp(lo[1], hi[1]) - c[1];
    let fx = (c[0] - lo[0]).abs().max((c[0] - hi[0]).abs());
    let fy = (c[1] - lo[1]).abs().max((c[1] - hi[1]).abs());
    nx * nx + ny * ny <= radius * radius && fx * fx + fy * fy >= radius * radius
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_tests() {
        assert!(segment_hits_box(
            [0.0, 0.0],
            [2.0, 2.0],
            [0.9, 0.9],
            [1.1, 1.1]
        ));
        assert!(!segment_hits_box(
            [0.0, 0.0],
            [2.0, 0.0],
            [0.5, 0.1],
            [1.0, 0.5]
        ));
        assert!(segment_hits_box(
            [0.5, -1.0],
            [0.5, 1.0],
            [0.0, 0.0],
            [1.0, 0.2]
        ));
        assert!(circle_outline_hits_box(
            [0.0, 0.0],
            1.0,
            [0.9, -0.1],
            [1.1, 0.1]
        ));
        assert!(!circle_outline_hits_box(
            [0.0, 0.0],
            1.0,
            [-0.1, -0.1],
            [0.1, 0.1]
        ));
        assert!(!circle_outline_hits_box(
            [0.0, 0.0],
            1.0,
            [1.5, 1.5],
            [1.6, 1.6]
        ));
    }
}
