//! The rasterised true occupancy grid.

use sim2d::truth::{FREE, OCCUPIED, UNKNOWN};
use sim2d::{TrueGrid, World};

#[test]
fn grid_cells_agree_with_the_geometry() {
    for name in World::builtin_names() {
        let world = World::builtin(name).unwrap();
        let res = 0.05;
        let grid = TrueGrid::rasterize(&world, res, 0.5).unwrap();
        let (lo, hi) = world.bounds();
        assert!(grid.origin[0] <= lo[0] - 0.5 + 1e-9 && grid.origin[1] <= lo[1] - 0.5 + 1e-9);
        assert!(grid.origin[0] + grid.width as f64 * res >= hi[0] + 0.5);
        assert!(grid.origin[1] + grid.height as f64 * res >= hi[1] + 0.5);
        let spawn = world.spawn();
        let (c, r) = grid.cell_of([spawn.x, spawn.y]).unwrap();
        assert_eq!(grid.get(c, r), FREE, "{name}: spawn cell not free");
        let (mut occupied, mut free) = (0, 0);
        for row in 0..grid.height {
            for col in 0..grid.width {
                let centre = [
                    grid.origin[0] + (col as f64 + 0.5) * res,
                    grid.origin[1] + (row as f64 + 0.5) * res,
                ];
                let d = world.distance_to_surface(centre);
                match grid.get(col, row) {
                    OCCUPIED => {
                        occupied += 1;
                        assert!(d <= res * std::f64::consts::FRAC_1_SQRT_2 + 1e-9);
                    }
                    FREE => {
                        free += 1;
                        assert!(d >= res / 2.0 - 1e-9, "{name}: free cell at {centre:?}");
                        assert!(
                            !world.is_inside_solid(centre),
                            "{name}: free cell inside a solid at {centre:?}"
                        );
                    }
                    v => assert_eq!(v, UNKNOWN),
                }
            }
        }
        assert!(
            occupied > 100 && free > 1000,
            "{name}: {occupied} occupied, {free} free"
        );
    }
}

#[test]
fn wall_interiors_are_unknown_and_bad_resolutions_rejected() {
    let world = World::builtin("long_corridor").unwrap();
    let grid = TrueGrid::rasterize(&world, 0.02, 0.2).unwrap();
    // Inside the 0.15 m north corridor wall (y 0.925 .. 1.075).
    let (c, r) = grid.cell_of([20.01, 1.0]).unwrap();
    assert_eq!(grid.get(c, r), UNKNOWN);
    let (c, r) = grid.cell_of([20.01, 0.925]).unwrap();
    assert_eq!(grid.get(c, r), OCCUPIED);
    // Outside the closed world.
    let (c, r) = grid.cell_of([20.0, 2.0]).unwrap();
    assert_eq!(grid.get(c, r), UNKNOWN);
    assert!(TrueGrid::rasterize(&world, 0.0, 0.5).is_err());
    assert!(TrueGrid::rasterize(&world, f64::NAN, 0.5).is_err());
}
