//! The grids of a filter in the form its state file keeps ([`crate::filter`]'s snapshot): every
//! tile once, however many grids share it, and each grid as its tile rectangle with an index
//! into that list per slot. Loading gives back grids that share exactly the tiles they shared,
//! so a resumed filter has the same memory and copies on write at the same moments.

use std::collections::HashMap;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use super::{Cell, OccupancyGrid, OccupancyRow, Tile, MAX_TILES, TILE_CELLS, TILE_SIDE};

/// One grid without its tiles: its resolution, threshold and tile rectangle, and for every slot
/// of the rectangle (row-major) the index of its tile in the shared list, if it has one.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SavedGrid {
    resolution: f64,
    occ_threshold: f32,
    tx0: i32,
    ty0: i32,
    tw: i32,
    th: i32,
    slots: Vec<Option<u32>>,
}

/// Grids with their tiles listed once each.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct SavedGrids {
    /// The distinct tiles, each as its `TILE_SIDE²` cells, row-major.
    tiles: Vec<Vec<Cell>>,
    /// The grids, in the order given.
    grids: Vec<SavedGrid>,
}

impl SavedGrids {
    /// `grids` with every shared tile stored once.
    pub fn of<'a>(grids: impl IntoIterator<Item = &'a OccupancyGrid>) -> Self {
        let mut index: HashMap<*const Tile, u32> = HashMap::new();
        let mut tiles = Vec::new();
        let grids = grids
            .into_iter()
            .map(|g| SavedGrid {
                resolution: g.resolution,
                occ_threshold: g.occ_threshold,
                tx0: g.tx0,
                ty0: g.ty0,
                tw: g.tw,
                th: g.th,
                slots: g
                    .tiles
                    .iter()
                    .map(|slot| {
                        slot.as_ref().map(|t| {
                            *index.entry(Arc::as_ptr(t)).or_insert_with(|| {
                                tiles.push(t.cells.to_vec());
                                (tiles.len() - 1) as u32
                            })
                        })
                    })
                    .collect(),
            })
            .collect();
        Self { tiles, grids }
    }

    /// Distinct tiles stored.
    pub fn tile_count(&self) -> usize {
        self.tiles.len()
    }

    /// The grids back, sharing the tiles they shared. A message says what is wrong with a
    /// layout that no grid could have had.
    pub fn restore(&self) -> Result<Vec<OccupancyGrid>, String> {
        // A tile's bitmap depends on its grid's threshold; every grid of a filter has the
        // same one, and a tile met first under one threshold is built with it.
        let mut built: Vec<Option<Arc<Tile>>> = vec![None; self.tiles.len()];
        let mut out = Vec::with_capacity(self.grids.len());
        for (gi, g) in self.grids.iter().enumerate() {
            if !(g.resolution > 0.0 && g.resolution.is_finite()) {
                return Err(format!("grid {gi} has resolution {}", g.resolution));
            }
            if !(g.occ_threshold > 0.0 && g.occ_threshold < 1.0) {
                return Err(format!("grid {gi} has threshold {}", g.occ_threshold));
            }
            let area = g.tw as i64 * g.th as i64;
            if g.tw < 0 || g.th < 0 || area as u64 > MAX_TILES || area as usize != g.slots.len() {
                return Err(format!(
                    "grid {gi} has {} × {} tiles and {} slots",
                    g.tw,
                    g.th,
                    g.slots.len()
                ));
            }
            let reach = (1i64 << 30) / TILE_SIDE as i64;
            let inside =
                |t0: i32, n: i32| (t0 as i64).abs() <= reach && (t0 as i64 + n as i64) <= reach;
            if !inside(g.tx0, g.tw) || !inside(g.ty0, g.th) {
                return Err(format!("grid {gi} starts at tile ({}, {})", g.tx0, g.ty0));
            }
            let mut slots = Vec::with_capacity(g.slots.len());
            for slot in &g.slots {
                slots.push(match slot {
                    None => None,
                    Some(i) => Some(self.tile(&mut built, *i as usize, g.occ_threshold)?),
                });
            }
            let mut grid = OccupancyGrid::new(g.resolution, g.occ_threshold);
            (grid.tx0, grid.ty0, grid.tw, grid.th, grid.tiles) = (g.tx0, g.ty0, g.tw, g.th, slots);
            out.push(grid);
        }
        Ok(out)
    }

    /// Tile `i`, built at `threshold` the first time it is asked for.
    fn tile(
        &self,
        built: &mut [Option<Arc<Tile>>],
        i: usize,
        threshold: f32,
    ) -> Result<Arc<Tile>, String> {
        let cells = self
            .tiles
            .get(i)
            .ok_or_else(|| format!("tile {i} of {} is missing", self.tiles.len()))?;
        if let Some(t) = &built[i] {
            return Ok(Arc::clone(t));
        }
        if cells.len() != TILE_CELLS {
            return Err(format!(
                "tile {i} has {} cells, not {TILE_CELLS}",
                cells.len()
            ));
        }
        let mut tile = Tile {
            cells: [Cell::default(); TILE_CELLS],
            occupied: [0 as OccupancyRow; TILE_SIDE as usize],
        };
        tile.cells.copy_from_slice(cells);
        for c in 0..TILE_CELLS {
            tile.refresh(c, threshold);
        }
        let tile = Arc::new(tile);
        built[i] = Some(Arc::clone(&tile));
        Ok(tile)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shared_tiles_are_stored_once_and_shared_again() {
        let mut a = OccupancyGrid::new(0.05, 0.25);
        a.trace_beam((0.0, 0.0), (3.0, 0.4), true);
        let mut b = a.clone();
        // b writes far away: one new tile, the first ones still shared with a.
        b.trace_beam((0.0, 0.0), (0.1, 2.5), true);
        let saved = SavedGrids::of([&a, &b]);
        let unique = {
            let mut v: Vec<usize> = a.tile_addresses().chain(b.tile_addresses()).collect();
            v.sort_unstable();
            v.dedup();
            v.len()
        };
        assert_eq!(saved.tile_count(), unique);
        let back = saved.restore().unwrap();
        for (old, new) in [&a, &b].iter().zip(&back) {
            assert_eq!(old.visited_bounds(), new.visited_bounds());
            let rect = old.visited_bounds().unwrap();
            let bits = |g: &OccupancyGrid| -> Vec<u32> {
                g.probabilities(rect).iter().map(|p| p.to_bits()).collect()
            };
            assert_eq!(bits(old), bits(new));
            for iy in rect.min_y..=rect.max_y {
                assert_eq!(
                    old.tile(rect.min_x, iy).map(|t| t.occupied_row(iy)),
                    new.tile(rect.min_x, iy).map(|t| t.occupied_row(iy))
                );
            }
        }
        let (ix, iy) = a.cell_index(2.5, 0.33);
        assert!(a.shares_tile_with(&b, ix, iy));
        assert!(back[0].shares_tile_with(&back[1], ix, iy));
    }

    #[test]
    fn a_layout_no_grid_could_have_is_refused() {
        let mut a = OccupancyGrid::new(0.05, 0.25);
        a.trace_beam((0.0, 0.0), (3.0, 0.4), true);
        let mut saved = SavedGrids::of([&a]);
        saved.grids[0].slots.push(Some(0));
        assert!(saved.restore().err().unwrap().contains("slots"));
        let mut saved = SavedGrids::of([&a]);
        saved.tiles[0].pop();
        assert!(saved.restore().err().unwrap().contains("cells"));
        let mut saved = SavedGrids::of([&a]);
        saved.grids[0].slots[0] = Some(7);
        assert!(saved.restore().err().unwrap().contains("missing"));
    }
}
