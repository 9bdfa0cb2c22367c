//! Helpers shared by the integration tests (an independent reading of the world files).

use sim2d::{Pcg32, Pose2, World};

/// Surfaces of a world file read straight from its JSON, independent of `sim2d::World`.
pub struct AnalyticWorld {
    pub segments: Vec<([f64; 2], [f64; 2])>,
    pub circles: Vec<([f64; 2], f64)>,
}

fn point(v: &serde_json::Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

impl AnalyticWorld {
    pub fn from_json(json: &str) -> Self {
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        let mut segments = Vec::new();
        let mut circles = Vec::new();
        for s in v["shapes"].as_array().unwrap() {
            match s["kind"].as_str().unwrap() {
                "circle" => circles.push((point(&s["center"]), s["radius"].as_f64().unwrap())),
                kind => {
                    let pts: Vec<[f64; 2]> =
                        s["points"].as_array().unwrap().iter().map(point).collect();
                    let n = pts.len();
                    let edges = if kind == "polygon" { n } else { n - 1 };
                    for i in 0..edges {
                        segments.push((pts[i], pts[(i + 1) % n]));
                    }
                }
            }
        }
        Self { segments, circles }
    }

    /// First hit distance along the unit direction `d` from `o`, and whether the hit is
    /// numerically delicate (grazing a segment end or a circle tangent).
    pub fn cast(&self, o: [f64; 2], d: [f64; 2]) -> (f64, bool) {
        let mut best = f64::INFINITY;
        let mut delicate = false;
        for &(a, b) in &self.segments {
            // o + t d = a + u (b - a)
            let e = [b[0] - a[0], b[1] - a[1]];
            let denom = d[0] * (-e[1]) - d[1] * (-e[0]);
            if denom.abs() < 1e-12 {
                continue;
            }
            let r = [a[0] - o[0], a[1] - o[1]];
            let t = (r[0] * (-e[1]) - r[1] * (-e[0])) / denom;
            let u = (d[0] * r[1] - d[1] * r[0]) / denom;
            if t >= 0.0 && (-1e-9..=1.0 + 1e-9).contains(&u) && t < best {
                best = t;
                let len = e[0].hypot(e[1]);
                delicate = u * len < 1e-4 || (1.0 - u) * len < 1e-4;
            }
        }
        for &(c, radius) in &self.circles {
            let m = [o[0] - c[0], o[1] - c[1]];
            let b = m[0] * d[0] + m[1] * d[1];
            let cc = m[0] * m[0] + m[1] * m[1] - radius * radius;
            let disc = b * b - cc;
            if disc < 0.0 {
                continue;
            }
            let t = -b - disc.sqrt();
            if t >= 0.0 && t < best {
                best = t;
                delicate = disc < 1e-6;
            }
        }
        (best, delicate)
    }
}

/// A uniformly random pose where a disc of `radius` metres is free.
pub fn random_free_pose(world: &World, rng: &mut Pcg32, radius: f64) -> Pose2 {
    let (lo, hi) = world.bounds();
    loop {
        let x = lo[0] + rng.uniform() * (hi[0] - lo[0]);
        let y = lo[1] + rng.uniform() * (hi[1] - lo[1]);
        if world.is_disc_free([x, y], radius) {
            let theta = (rng.uniform() * 2.0 - 1.0) * std::f64::consts::PI;
            return Pose2::new(x, y, theta);
        }
    }
}

/// An empty 200 m x 200 m square room, for driving tests without walls nearby.
pub fn open_field() -> World {
    World::from_json(
        r#"{"name": "open_field", "spawn": [0, 0, 0], "shapes": [
        {"kind": "segment", "points": [[-100, -100], [100, -100], [100, 100], [-100, 100], [-100, -100]]}]}"#,
    )
    .unwrap()
}
