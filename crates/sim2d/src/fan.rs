//! Casting a whole fan of rays from one origin at once — what a lidar scan is.
//!
//! Instead of one BVH traversal per beam, a scan asks the BVH once for the surfaces within
//! range, and each surface then tests only the beams inside the angle it subtends from the
//! laser (an angular sweep, like a 1-D z-buffer). Every beam–surface intersection is computed in
//! double precision, exactly like [`World::cast_ray`] refines its hits, so both give the same
//! distances (to rounding); the sweep is several times faster for a full scan.

use std::f64::consts::{PI, TAU};

use rapier2d::parry::bounding_volume::Aabb;
use rapier2d::parry::math::Vector;

use crate::pose::Pose2;
use crate::world::{Surface, World};

/// The beam directions of a scanner in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub struct BeamFan {
    angle_min: f64,
    angle_increment: f64,
    directions: Vec<[f64; 2]>,
}

impl BeamFan {
    /// `count` beams, beam `k` at `angle_min + k * angle_increment` radians (laser frame),
    /// spanning at most one turn (`|angle_increment| · (count − 1) ≤ 2π`, as
    /// [`crate::LidarSpec::validate`] checks).
    ///
    /// # Panics
    /// If `angle_increment` is zero or not finite.
    pub fn new(angle_min: f64, angle_increment: f64, count: usize) -> Self {
        assert!(
            angle_increment.is_finite() && angle_increment != 0.0,
            "angle_increment must be finite and non-zero"
        );
        let directions = (0..count)
            .map(|k| {
                let (s, c) = (angle_min + k as f64 * angle_increment).sin_cos();
                [c, s]
            })
            .collect();
        Self {
            angle_min,
            angle_increment,
            directions,
        }
    }

    /// Number of beams.
    pub fn len(&self) -> usize {
        self.directions.len()
    }

    /// Whether the fan has no beam.
    pub fn is_empty(&self) -> bool {
        self.directions.is_empty()
    }

    /// Unit direction of every beam in the laser frame.
    pub fn directions(&self) -> &[[f64; 2]] {
        &self.directions
    }

    /// Angle `p` is seen at, in beam units from beam 0 (in `[0, 2π / |increment|)`).
    fn beam_coordinate(&self, p: [f64; 2]) -> f64 {
        let rel = (p[1].atan2(p[0]) - self.angle_min) * self.angle_increment.signum();
        rel.rem_euclid(TAU) / self.angle_increment.abs()
    }
}

impl World {
    /// Distances (metres) from the laser at `laser` along every beam of `fan` to the first
    /// surface, `+inf` where there is none within `max_range` metres; written to `out`.
    ///
    /// # Panics
    /// If `out.len() != fan.len()`.
    pub fn cast_fan(&self, laser: &Pose2, fan: &BeamFan, max_range: f64, out: &mut [f64]) {
        assert_eq!(
            out.len(),
            fan.len(),
            "output length must equal the beam count"
        );
        out.fill(f64::INFINITY);
        let n = fan.len();
        if n == 0 {
            return;
        }
        let reach = max_range + 1e-3;
        let query = Aabb::new(
            Vector::new((laser.x - reach) as f32, (laser.y - reach) as f32),
            Vector::new((laser.x + reach) as f32, (laser.y + reach) as f32),
        );
        let (s, c) = laser.theta.sin_cos();
        // World point -> laser frame.
        let to_laser = |p: [f64; 2]| {
            let (dx, dy) = (p[0] - laser.x, p[1] - laser.y);
            [c * dx + s * dy, -s * dx + c * dy]
        };
        let beams_per_turn = TAU / fan.angle_increment.abs();
        for leaf in self.bvh().intersect_aabb(&query) {
            match self.surfaces()[leaf as usize] {
                Surface::Segment { a, b } => {
                    let (a, b) = (to_laser(a), to_laser(b));
                    let e = [b[0] - a[0], b[1] - a[1]];
                    let a_cross_e = a[0] * e[1] - a[1] * e[0];
                    if a_cross_e == 0.0 {
                        continue; // seen edge-on: no beam crosses it
                    }
                    let (mut lo, mut hi) = (fan.beam_coordinate(a), fan.beam_coordinate(b));
                    if lo > hi {
                        std::mem::swap(&mut lo, &mut hi);
                    }
                    if (hi - lo) * fan.angle_increment.abs() > PI {
                        (lo, hi) = (hi, lo + beams_per_turn);
                    }
                    let hit = |d: [f64; 2]| {
                        let denom = d[0] * e[1] - d[1] * e[0];
                        if denom.abs() < 1e-12 {
                            return None;
                        }
                        let t = a_cross_e / denom;
                        let u = (a[0] * d[1] - a[1] * d[0]) / denom;
                        (t >= 0.0 && (0.0..=1.0).contains(&u) && t <= max_range).then_some(t)
                    };
                    visit_beams(lo, hi, n, beams_per_turn, |k| {
                        if let Some(t) = hit(fan.directions[k]) {
                            out[k] = out[k].min(t);
                        }
                    });
                }
                Surface::Circle { center, radius } => {
                    let m = to_laser(center);
                    let dist = m[0].hypot(m[1]);
                    if dist - radius > max_range {
                        continue;
                    }
                    let (lo, hi) = if dist <= radius {
                        (0.0, beams_per_turn)
                    } else {
                        let mid = fan.beam_coordinate(m);
                        let half = (radius / dist).asin() / fan.angle_increment.abs();
                        (mid - half, mid + half)
                    };
                    let c2 = dist * dist - radius * radius;
                    let hit = |d: [f64; 2]| {
                        let b = -(m[0] * d[0] + m[1] * d[1]);
                        let disc = b * b - c2;
                        if disc < 0.0 {
                            return None;
                        }
                        let t = -b - disc.sqrt();
                        (t >= 0.0 && t <= max_range).then_some(t)
                    };
                    visit_beams(lo, hi, n, beams_per_turn, |k| {
                        if let Some(t) = hit(fan.directions[k]) {
                            out[k] = out[k].min(t);
                        }
                    });
                }
            }
        }
    }
}

/// Calls `visit` for every beam `k < n` whose coordinate (beam units) lies in `[lo, hi]`,
/// modulo one turn of `beams_per_turn`, with a little slack so that beams through a vertex are
/// tried on both edges (the exact test then decides).
fn visit_beams(lo: f64, hi: f64, n: usize, beams_per_turn: f64, mut visit: impl FnMut(usize)) {
    const SLACK: f64 = 1e-6;
    for wrap in [-beams_per_turn, 0.0, beams_per_turn] {
        let last = (hi + wrap + SLACK).floor();
        if last < 0.0 {
            continue;
        }
        let first = (lo + wrap - SLACK).ceil().max(0.0) as usize;
        let last = (last as usize).min(n - 1);
        for k in first..=last {
            visit(k);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Pcg32;

    #[test]
    fn fan_equals_single_ray_casts() {
        for name in World::builtin_names() {
            let world = World::builtin(name).unwrap();
            let mut rng = Pcg32::new(5, 5);
            let (lo, hi) = world.bounds();
            let fans = [
                BeamFan::new(0.0, 1f64.to_radians(), 360),
                BeamFan::new(-2.356, 0.25f64.to_radians(), 1081),
                BeamFan::new(1.0, -0.7f64.to_radians(), 200),
            ];
            for trial in 0..60 {
                let p = [
                    lo[0] + rng.uniform() * (hi[0] - lo[0]),
                    lo[1] + rng.uniform() * (hi[1] - lo[1]),
                ];
                if !world.is_disc_free(p, 0.05) {
                    continue;
                }
                let laser = Pose2::new(p[0], p[1], rng.uniform() * 7.0 - 3.5);
                let fan = &fans[trial % fans.len()];
                let max_range = [3.5, 30.0][trial % 2];
                let mut out = vec![0.0; fan.len()];
                world.cast_fan(&laser, fan, max_range, &mut out);
                for (k, d) in fan.directions().iter().enumerate() {
                    let (s, c) = laser.theta.sin_cos();
                    let dir = [c * d[0] - s * d[1], s * d[0] + c * d[1]];
                    let single = world.cast_ray(p, dir, max_range).unwrap_or(f64::INFINITY);
                    let fanned = out[k];
                    let same = (single.is_infinite() && fanned.is_infinite())
                        || (single - fanned).abs() < 1e-6;
                    assert!(
                        same,
                        "{name}: beam {k} at {laser:?}: ray {single}, fan {fanned}"
                    );
                }
            }
        }
    }
}
