//! Synthetic worlds of wall segments with an exact ray caster, for the tests and benchmarks.
//! Independent of the code under test: a plain ray–segment intersection, no grid.

use crate::laser::LaserGeometry;
use crate::pose::Pose2;

/// A world made of wall segments `[x0, y0, x1, y1]`, metres.
pub struct Room {
    /// The walls, each `[x0, y0, x1, y1]` in metres.
    pub segments: Vec<[f64; 4]>,
}

impl Default for Room {
    fn default() -> Self {
        Self::new()
    }
}

impl Room {
    /// A 20 m × 12 m office: outer walls and two rows of six boxes (the benchmark's world).
    pub fn office() -> Self {
        let mut segments = Vec::new();
        let mut rect = |x0: f64, y0: f64, x1: f64, y1: f64| {
            let p = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)];
            for i in 0..4 {
                let (a, b) = (p[i], p[(i + 1) % 4]);
                segments.push([a.0, a.1, b.0, b.1]);
            }
        };
        rect(0.013, 0.021, 20.013, 12.021);
        for i in 0..6 {
            let x = 2.0 + 3.0 * i as f64;
            rect(x, 3.0, x + 0.7, 3.5);
            rect(x + 1.0, 8.0, x + 1.4, 9.1);
        }
        Self { segments }
    }

    /// A 6 m × 4 m room with a box and an alcove, corners near (0,0) and (6,4).
    pub fn new() -> Self {
        let mut segments = Vec::new();
        let mut poly = |pts: &[(f64, f64)]| {
            for i in 0..pts.len() {
                let a = pts[i];
                let b = pts[(i + 1) % pts.len()];
                // Shifted off the cell boundaries, as real walls are.
                segments.push([a.0 + 0.013, a.1 + 0.021, b.0 + 0.013, b.1 + 0.021]);
            }
        };
        poly(&[
            (0.0, 0.0),
            (6.0, 0.0),
            (6.0, 1.5),
            (6.8, 1.5),
            (6.8, 2.5),
            (6.0, 2.5),
            (6.0, 4.0),
            (0.0, 4.0),
        ]);
        poly(&[(2.0, 1.0), (2.6, 1.0), (2.6, 1.4), (2.0, 1.4)]);
        poly(&[(4.0, 2.8), (4.3, 2.8), (4.3, 3.3), (4.0, 3.3)]);
        Self { segments }
    }

    /// Range along a ray, metres (infinity when nothing is hit).
    pub fn cast(&self, ox: f64, oy: f64, dx: f64, dy: f64) -> f64 {
        let mut best = f64::INFINITY;
        for s in &self.segments {
            let (ex, ey) = (s[2] - s[0], s[3] - s[1]);
            let den = dx * ey - dy * ex;
            if den.abs() < 1e-12 {
                continue;
            }
            let (wx, wy) = (s[0] - ox, s[1] - oy);
            let t = (wx * ey - wy * ex) / den;
            let u = (wx * dy - wy * dx) / den;
            if t > 0.0 && (0.0..=1.0).contains(&u) && t < best {
                best = t;
            }
        }
        best
    }

    /// A scan of the room from a robot pose.
    pub fn scan(&self, laser: &LaserGeometry, robot: &Pose2) -> Vec<f64> {
        let l = robot.compose(&laser.offset);
        (0..laser.count())
            .map(|k| {
                let a = l.theta + laser.angle_min + k as f64 * laser.angle_increment;
                let r = self.cast(l.x, l.y, a.cos(), a.sin());
                if r < laser.range_max {
                    r
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }
}

/// A 360-beam laser at 1°, 0.1–8 m.
pub fn laser360() -> LaserGeometry {
    LaserGeometry::new(
        -std::f64::consts::PI,
        std::f64::consts::PI / 180.0,
        360,
        0.1,
        8.0,
        Pose2::IDENTITY,
    )
    .unwrap()
}
