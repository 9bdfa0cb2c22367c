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
    // Cell counts too large for usize must be refused, not wrap to an empty grid.
    assert!(TrueGrid::rasterize(&world, 1e-300, 0.5).is_err());
    assert!(TrueGrid::rasterize(&world, 0.05, 1e20).is_err());
}

#[test]
fn world_coordinates_beyond_the_geometry_precision_are_refused() {
    let room = |extra: &str| {
        format!(
            r#"{{"name": "far", "spawn": [0, 0, 0], "shapes": [
            {{"kind": "segment", "points": [[-2, -2], [2, -2], [2, 2], [-2, 2], [-2, -2]]}}{extra}]}}"#
        )
    };
    assert!(World::from_json(&room("")).is_ok());
    let far_segment = r#", {"kind": "segment", "points": [[1e30, 0], [1e30, 1]]}"#;
    let err = World::from_json(&room(far_segment))
        .unwrap_err()
        .to_string();
    assert!(err.contains("beyond ±10000 m"), "{err}");
    let far_circle = r#", {"kind": "circle", "center": [20000, 20000], "radius": 1}"#;
    assert!(World::from_json(&room(far_circle)).is_err());
    let huge_circle = r#", {"kind": "circle", "center": [0, 0], "radius": 1e9}"#;
    assert!(World::from_json(&room(huge_circle)).is_err());
    let near = r#", {"kind": "circle", "center": [9000, -9000], "radius": 1}"#;
    assert!(World::from_json(&room(near)).is_ok());
    // An empty route is a mistake, not a run that goes nowhere.
    let no_waypoints = room("").replacen("\"shapes\"", "\"route\": [], \"shapes\"", 1);
    let err = World::from_json(&no_waypoints).unwrap_err().to_string();
    assert!(err.contains("'route' is empty"), "{err}");
}
