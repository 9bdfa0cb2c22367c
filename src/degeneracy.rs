//! How well a scan constrains the robot's position, and keeping the odometry's prediction
//! along a direction the scan cannot see (beyond the paper; `degenerate_ratio` in the config).
//!
//! A beam endpoint on a surface tells the matcher where the robot is along that surface's
//! normal and nothing along the surface. Summing `n nᵀ` over the scan's surface normals gives
//! a 2×2 scatter whose eigenvalues count the beams that constrain each direction. In a
//! corridor every normal is across it: the smaller eigenvalue is close to zero, and a
//! matcher that moves along the corridor follows noise in the map (rounding to cells,
//! earlier drift), not the scan. There the prediction, which came from odometry, is the
//! better estimate. This is the degeneracy test and "solution remapping" of Zhang, Kaess and
//! Singh ("On degeneracy of optimization-based state estimation problems", ICRA 2016), with a
//! soft weight instead of a hard cut so that no pose jumps when a doorway comes into view.
//!
//! With the ratio `ρ = λ_min / λ_max` and the configured `ρ₀`, the match's move from the
//! prediction along the weak direction is scaled by `ρ² / (ρ² + ρ₀²)`; its move along the
//! strong direction and its heading are kept.

use crate::pose::Pose2;

/// Neighbours on each side whose chord gives a point's surface direction: the chord from
/// point `i − SPAN` to `i + SPAN` (in beam order) averages out the range noise of single
/// points.
const SPAN: usize = 2;
/// The longest chord taken as one surface, metres, at the least: a longer one spans a depth
/// jump or a surface seen nearly edge-on.
const MAX_CHORD_M: f64 = 0.3;
/// ... and relative to the point's range (the chord of a surface 10 m away may be 1 m).
const MAX_CHORD_PER_RANGE: f64 = 0.1;

/// The scatter of a scan's surface normals in the laser frame, reduced to what the
/// correction needs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalScatter {
    /// `λ_min / λ_max` of `Σ n nᵀ`, in [0, 1]; 1 when the scan has no usable surface.
    pub ratio: f64,
    /// The weak direction (the eigenvector of `λ_min`), radians in the laser frame.
    pub weak_angle: f64,
    /// Number of surface normals summed; with none, nothing is corrected.
    pub normals: usize,
}

impl Default for NormalScatter {
    /// A scan with no usable surface: nothing is corrected.
    fn default() -> Self {
        Self {
            ratio: 1.0,
            weak_angle: 0.0,
            normals: 0,
        }
    }
}

impl NormalScatter {
    /// The scatter of the normals of `points` (endpoints in beam order, laser frame, metres).
    pub fn of(points: &[[f64; 2]]) -> Self {
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        let mut normals = 0usize;
        for i in SPAN..points.len().saturating_sub(SPAN) {
            let (a, b, p) = (points[i - SPAN], points[i + SPAN], points[i]);
            let (tx, ty) = (b[0] - a[0], b[1] - a[1]);
            let chord = tx.hypot(ty);
            let limit = MAX_CHORD_M.max(MAX_CHORD_PER_RANGE * p[0].hypot(p[1]));
            if !(chord > 0.0 && chord <= limit) {
                continue;
            }
            // The normal (−ty, tx)/chord; n nᵀ does not depend on its sign.
            let (nx, ny) = (-ty / chord, tx / chord);
            sxx += nx * nx;
            sxy += nx * ny;
            syy += ny * ny;
            normals += 1;
        }
        if normals == 0 {
            return Self::default();
        }
        let mean = 0.5 * (sxx + syy);
        let half_gap = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
        let (lmax, lmin) = (mean + half_gap, (mean - half_gap).max(0.0));
        // The strong direction is at ½·atan2(2 sxy, sxx − syy); the weak one is across it.
        let strong = 0.5 * (2.0 * sxy).atan2(sxx - syy);
        Self {
            ratio: if lmax > 0.0 { lmin / lmax } else { 1.0 },
            weak_angle: strong + std::f64::consts::FRAC_PI_2,
            normals,
        }
    }

    /// The share of the match's move along the weak direction that is kept:
    /// `ρ² / (ρ² + ρ₀²)`, 1 when `reference_ratio` (ρ₀) is 0.
    pub fn kept_share(&self, reference_ratio: f64) -> f64 {
        if reference_ratio <= 0.0 {
            return 1.0;
        }
        let r2 = self.ratio * self.ratio;
        r2 / (r2 + reference_ratio * reference_ratio)
    }

    /// `matched` with its move from `predicted` along the weak direction scaled by
    /// [`kept_share`](Self::kept_share). Both are robot poses in the map frame; the laser sits
    /// at `laser_yaw` radians on the robot. The heading is the match's.
    pub fn constrain(
        &self,
        predicted: &Pose2,
        matched: &Pose2,
        laser_yaw: f64,
        reference_ratio: f64,
    ) -> Pose2 {
        let share = self.kept_share(reference_ratio);
        if self.normals == 0 || share >= 1.0 {
            return *matched;
        }
        // The weak direction in the map frame, from the predicted heading: the match moves
        // the heading by a few hundredths of a radian at most, which does not change it.
        let (s, c) = (self.weak_angle + laser_yaw + predicted.theta).sin_cos();
        let along = (matched.x - predicted.x) * c + (matched.y - predicted.y) * s;
        let back = (1.0 - share) * along;
        Pose2::new(matched.x - back * c, matched.y - back * s, matched.theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Points every 0.05 m along the segment from `a` to `b`.
    fn wall(a: [f64; 2], b: [f64; 2]) -> Vec<[f64; 2]> {
        let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / 0.05).round() as usize;
        (0..=n)
            .map(|i| {
                let t = i as f64 / n as f64;
                [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
            })
            .collect()
    }

    #[test]
    fn a_corridor_along_x_is_weak_along_x() {
        // Two walls at y = ±1 from x = −3 to 3: every normal is along y.
        let mut points = wall([3.0, 1.0], [-3.0, 1.0]);
        points.extend(wall([-3.0, -1.0], [3.0, -1.0]));
        let s = NormalScatter::of(&points);
        assert!(s.ratio < 1e-9, "{s:?}");
        assert!(s.weak_angle.cos().abs() > 1.0 - 1e-9, "{s:?}");
        // Normals across the gap between the walls are refused (the chord spans 2 m).
        assert_eq!(s.normals, points.len() - 4 - 4);
    }

    #[test]
    fn a_square_room_is_constrained_both_ways() {
        let mut points = wall([2.0, -2.0], [2.0, 2.0]);
        points.extend(wall([2.0, 2.0], [-2.0, 2.0]));
        points.extend(wall([-2.0, 2.0], [-2.0, -2.0]));
        points.extend(wall([-2.0, -2.0], [2.0, -2.0]));
        let s = NormalScatter::of(&points);
        assert!(s.ratio > 0.95, "{s:?}");
        let expected = 1.0 / (1.0 + (0.05 / s.ratio).powi(2));
        assert!((s.kept_share(0.05) - expected).abs() < 1e-12);
    }

    #[test]
    fn the_weak_direction_turns_with_the_walls() {
        // The corridor of the first test turned by 30°: weak along 30°.
        let (sn, cs) = 30f64.to_radians().sin_cos();
        let turn = |p: [f64; 2]| [cs * p[0] - sn * p[1], sn * p[0] + cs * p[1]];
        let mut points: Vec<[f64; 2]> = wall([3.0, 1.0], [-3.0, 1.0])
            .into_iter()
            .map(turn)
            .collect();
        points.extend(wall([-3.0, -1.0], [3.0, -1.0]).into_iter().map(turn));
        let s = NormalScatter::of(&points);
        let d = s.weak_angle - 30f64.to_radians();
        assert!(d.sin().abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn no_usable_surface_corrects_nothing() {
        let s = NormalScatter::of(&[[1.0, 0.0], [0.0, 5.0]]);
        assert_eq!((s.ratio, s.normals), (1.0, 0));
        let p = Pose2::new(1.0, 2.0, 0.3);
        let m = Pose2::new(1.2, 1.9, 0.31);
        assert_eq!(s.constrain(&p, &m, 0.0, 0.05), m);
    }

    #[test]
    fn the_move_along_the_weak_direction_is_taken_back() {
        // Weak along the laser's x; the robot faces +y (θ = π/2) and the laser is mounted
        // turned by π/2 more, so the weak direction in the map is along −x.
        let s = NormalScatter {
            ratio: 0.0,
            weak_angle: 0.0,
            normals: 100,
        };
        let half_pi = std::f64::consts::FRAC_PI_2;
        let predicted = Pose2::new(1.0, 2.0, half_pi);
        let matched = Pose2::new(1.3, 2.1, half_pi + 0.02);
        let c = s.constrain(&predicted, &matched, half_pi, 0.05);
        assert!(
            (c.x - 1.0).abs() < 1e-12 && (c.y - 2.1).abs() < 1e-12,
            "{c:?}"
        );
        assert_eq!(c.theta, matched.theta);
        // Off, the match is kept.
        assert_eq!(s.constrain(&predicted, &matched, half_pi, 0.0), matched);
        // At ρ = ρ₀ half the move is kept.
        let half = NormalScatter { ratio: 0.05, ..s };
        let c = half.constrain(&predicted, &matched, 0.0, 0.05);
        assert!(
            (c.x - matched.x).abs() < 1e-12 && (c.y - 2.05).abs() < 1e-12,
            "{c:?}"
        );
    }
}
