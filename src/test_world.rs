//! Test support: a synthetic room of wall segments with an exact ray caster, independent of
//! the code under test.

use crate::laser::LaserGeometry;
use crate::pose::Pose2;

pub struct Room {
    pub segments: Vec<[f64; 4]>,
}

impl Room {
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
