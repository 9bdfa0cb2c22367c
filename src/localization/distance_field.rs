//! The frozen map as a distance field: for every cell, the distance (metres) from its centre
//! to the centre of the nearest occupied cell, capped, by the exact Euclidean distance
//! transform of Felzenszwalb and Huttenlocher (2012), "Distance transforms of sampled
//! functions": the squared distance is the lower envelope of parabolas, computed along the
//! columns and then along the rows.

use crate::error::SlamError;

/// A cell with a ROS value above this is occupied (map_server's `occupied_thresh` 0.65).
pub const OCCUPIED_ABOVE: i8 = 65;
/// A cell with a ROS value from 0 up to this is free (map_server's `free_thresh` 0.196).
pub const FREE_UP_TO: i8 = 19;
/// The most cells of a map to localize in (as [`crate::filter::MAX_MAP_CELLS`]).
pub const MAX_CELLS: usize = 1 << 26;

/// Distances to the nearest occupied cell, and the free cells.
#[derive(Clone, Debug)]
pub struct DistanceField {
    resolution: f64,
    origin: (f64, f64),
    width: usize,
    height: usize,
    /// Row-major from the lowest y, metres, at most `cap`.
    distance: Vec<f32>,
    cap: f64,
    /// Indices of the free cells.
    free: Vec<u32>,
}

impl DistanceField {
    /// The field of a map of ROS values (`height` rows of `width`, row 0 at the lowest y;
    /// -1 unknown, 0–100 occupancy) with cells of `resolution` metres whose cell (0, 0) has
    /// its corner at `origin` (x m, y m); distances are capped at `cap` metres.
    pub fn new(
        values: &[i8],
        width: usize,
        height: usize,
        resolution: f64,
        origin: (f64, f64),
        cap: f64,
    ) -> Result<Self, SlamError> {
        let bad = |m: String| Err(SlamError::config(format!("localization map: {m}")));
        if width == 0 || height == 0 {
            return bad("the map is empty".into());
        }
        if width.saturating_mul(height) > MAX_CELLS {
            return bad(format!(
                "{width} × {height} cells, above the limit of {MAX_CELLS}: use a coarser map"
            ));
        }
        if values.len() != width * height {
            return bad(format!(
                "{} values for {width} × {height} cells",
                values.len()
            ));
        }
        if !(resolution.is_finite() && resolution > 0.0) {
            return bad(format!("resolution must be > 0 metres, got {resolution}"));
        }
        if !(origin.0.is_finite() && origin.1.is_finite()) {
            return bad("the origin must be finite".into());
        }
        if !(cap.is_finite() && cap > 0.0) {
            return bad(format!("the distance cap must be > 0 metres, got {cap}"));
        }
        let free: Vec<u32> = (0..values.len())
            .filter(|&i| (0..=FREE_UP_TO).contains(&values[i]))
            .map(|i| i as u32)
            .collect();
        if free.is_empty() {
            return bad("no free cell to localize in".into());
        }
        if !values.iter().any(|&v| v > OCCUPIED_ABOVE) {
            return bad("no occupied cell: a map without walls cannot localize a laser".into());
        }
        let distance = squared_distances(values, width, height)
            .into_iter()
            .map(|d2| (d2.sqrt() * resolution).min(cap) as f32)
            .collect();
        Ok(Self {
            resolution,
            origin,
            width,
            height,
            distance,
            cap,
            free,
        })
    }

    /// Metres per cell.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// The distance (metres) from the point to the nearest occupied cell, the cap outside
    /// the map.
    #[inline]
    pub fn distance_at(&self, x: f64, y: f64) -> f64 {
        let fx = (x - self.origin.0) / self.resolution;
        let fy = (y - self.origin.1) / self.resolution;
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.width as f64 && fy < self.height as f64) {
            return self.cap;
        }
        self.distance[fy as usize * self.width + fx as usize] as f64
    }

    /// Whether the point lies in a free cell.
    pub fn is_free(&self, x: f64, y: f64) -> bool {
        let fx = (x - self.origin.0) / self.resolution;
        let fy = (y - self.origin.1) / self.resolution;
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.width as f64 && fy < self.height as f64) {
            return false;
        }
        let i = (fy as usize * self.width + fx as usize) as u32;
        self.free.binary_search(&i).is_ok()
    }

    /// Number of free cells.
    pub fn free_cells(&self) -> usize {
        self.free.len()
    }

    /// The corner (x m, y m) of free cell number `k` (0 ≤ k < [`free_cells`](Self::free_cells)).
    pub fn free_cell_corner(&self, k: usize) -> (f64, f64) {
        let i = self.free[k] as usize;
        let (cx, cy) = (i % self.width, i / self.width);
        (
            self.origin.0 + cx as f64 * self.resolution,
            self.origin.1 + cy as f64 * self.resolution,
        )
    }
}

/// Squared distances in cells from each cell to the nearest occupied one (a large value
/// where there is none).
fn squared_distances(values: &[i8], width: usize, height: usize) -> Vec<f64> {
    // Larger than any squared distance within the map, small enough to stay exact in sums.
    let far = ((width + height) as f64).powi(2) * 4.0 + 1.0;
    let mut grid: Vec<f64> = values
        .iter()
        .map(|&v| if v > OCCUPIED_ABOVE { 0.0 } else { far })
        .collect();
    let n = width.max(height);
    let mut scratch = Envelope::new(n);
    let mut column = vec![0.0; height];
    for x in 0..width {
        for y in 0..height {
            column[y] = grid[y * width + x];
        }
        scratch.transform(&mut column);
        for y in 0..height {
            grid[y * width + x] = column[y];
        }
    }
    for row in grid.chunks_exact_mut(width) {
        scratch.transform(row);
    }
    grid
}

/// The 1-D transform's working arrays: the parabolas of the lower envelope and their
/// boundaries.
struct Envelope {
    vertex: Vec<usize>,
    boundary: Vec<f64>,
    out: Vec<f64>,
}

impl Envelope {
    fn new(n: usize) -> Self {
        Self {
            vertex: vec![0; n],
            boundary: vec![0.0; n + 1],
            out: vec![0.0; n],
        }
    }

    /// `f` replaced by `min_q ((p − q)² + f(q))` for every `p`.
    fn transform(&mut self, f: &mut [f64]) {
        let n = f.len();
        let (v, z) = (&mut self.vertex, &mut self.boundary);
        let meet = |q: usize, p: usize, f: &[f64]| {
            ((f[q] + (q * q) as f64) - (f[p] + (p * p) as f64)) / (2.0 * (q as f64 - p as f64))
        };
        let mut k = 0;
        v[0] = 0;
        z[0] = f64::NEG_INFINITY;
        z[1] = f64::INFINITY;
        for q in 1..n {
            let mut s = meet(q, v[k], f);
            while s <= z[k] {
                k -= 1;
                s = meet(q, v[k], f);
            }
            k += 1;
            v[k] = q;
            z[k] = s;
            z[k + 1] = f64::INFINITY;
        }
        k = 0;
        for q in 0..n {
            while z[k + 1] < q as f64 {
                k += 1;
            }
            let d = q as f64 - v[k] as f64;
            self.out[q] = d * d + f[v[k]];
        }
        f.copy_from_slice(&self.out[..n]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_are_the_euclidean_ones_computed_by_hand() {
        // A 7 × 5 map, free, with one occupied cell at (2, 1) and one at (6, 4).
        let (w, h) = (7, 5);
        let mut v = vec![0i8; w * h];
        v[w + 2] = 100;
        v[4 * w + 6] = 100;
        let f = DistanceField::new(&v, w, h, 0.1, (0.0, 0.0), 10.0).unwrap();
        for y in 0..h {
            for x in 0..w {
                let d1 = ((x as f64 - 2.0).powi(2) + (y as f64 - 1.0).powi(2)).sqrt();
                let d2 = ((x as f64 - 6.0).powi(2) + (y as f64 - 4.0).powi(2)).sqrt();
                let want = 0.1 * d1.min(d2);
                let got = f.distance_at(0.1 * x as f64 + 0.05, 0.1 * y as f64 + 0.05);
                assert!(
                    (got - want).abs() < 1e-6,
                    "({x}, {y}): {got} against {want}"
                );
            }
        }
        // Outside the map: the cap.
        assert_eq!(f.distance_at(-1.0, 0.0), 10.0);
        assert_eq!(f.free_cells(), w * h - 2);
        assert!(f.is_free(0.05, 0.05) && !f.is_free(0.25, 0.15));
        assert_eq!(f.free_cell_corner(0), (0.0, 0.0));
    }

    #[test]
    fn maps_that_cannot_localize_are_refused() {
        let e = |v: &[i8], w, h| DistanceField::new(v, w, h, 0.05, (0.0, 0.0), 2.0).unwrap_err();
        assert!(e(&[], 0, 0).to_string().contains("empty"));
        assert!(e(&[0, 0, 0, 0], 2, 2)
            .to_string()
            .contains("no occupied cell"));
        assert!(e(&[100, 100, -1, -1], 2, 2)
            .to_string()
            .contains("no free cell"));
        assert!(e(&[0, 100, 0], 2, 2).to_string().contains("3 values"));
    }
}
