//! Planar rigid-body poses: composition, inverse, relative pose and the one angle wrap.

use std::f64::consts::PI;

/// Wraps an angle to (-π, π] radians. The only angle wrap in the crate.
#[inline]
pub fn wrap_angle(angle: f64) -> f64 {
    if angle > -PI && angle <= PI {
        return angle;
    }
    let mut a = angle % (2.0 * PI);
    if a <= -PI {
        a += 2.0 * PI;
    } else if a > PI {
        a -= 2.0 * PI;
    }
    a
}

/// A pose in the plane: position in metres, heading `theta` in radians (kept wrapped).
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Pose2 {
    /// Position x, metres.
    pub x: f64,
    /// Position y, metres.
    pub y: f64,
    /// Heading, radians in (−π, π].
    pub theta: f64,
}

impl Pose2 {
    /// A pose with its heading wrapped to (-π, π].
    #[inline]
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self {
            x,
            y,
            theta: wrap_angle(theta),
        }
    }

    /// The pose at the origin, heading 0.
    pub const IDENTITY: Pose2 = Pose2 {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };

    /// `self ⊕ other`: `other` expressed in `self`'s frame, taken to the world frame.
    #[inline]
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            self.theta + other.theta,
        )
    }

    /// The inverse transform: `p.compose(&p.inverse())` is the identity.
    #[inline]
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            -(c * self.x + s * self.y),
            s * self.x - c * self.y,
            -self.theta,
        )
    }

    /// `self ⊖ other` in the notation of docs/ALGORITHM.md ("Notation"): the pose of `other`
    /// seen from `self`, i.e. `self⁻¹ ⊕ other` (the motion from `self` to `other`, in `self`'s
    /// frame).
    #[inline]
    pub fn relative(&self, other: &Pose2) -> Pose2 {
        self.inverse().compose(other)
    }

    /// Maps a point given in this pose's frame to the world frame (metres).
    #[inline]
    pub fn transform_point(&self, px: f64, py: f64) -> (f64, f64) {
        let (s, c) = self.theta.sin_cos();
        (self.x + c * px - s * py, self.y + s * px + c * py)
    }

    /// The pose a fraction `f` of the way from `self` to `other`: x and y linearly, the
    /// heading along the shorter way round.
    #[inline]
    pub fn interpolate(&self, other: &Pose2, f: f64) -> Pose2 {
        Pose2::new(
            self.x + f * (other.x - self.x),
            self.y + f * (other.y - self.y),
            self.theta + f * wrap_angle(other.theta - self.theta),
        )
    }

    /// Euclidean distance between positions, metres.
    #[inline]
    pub fn distance(&self, other: &Pose2) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// Whether x, y and theta are all finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &Pose2, b: &Pose2) -> bool {
        (a.x - b.x).abs() < 1e-12
            && (a.y - b.y).abs() < 1e-12
            && wrap_angle(a.theta - b.theta).abs() < 1e-12
    }

    #[test]
    fn wrap_angle_range() {
        assert_eq!(wrap_angle(0.0), 0.0);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(2.0 * PI + 0.1) - 0.1).abs() < 1e-12);
        assert!((wrap_angle(-2.0 * PI - 0.1) + 0.1).abs() < 1e-12);
        for k in -50..50 {
            let a = wrap_angle(k as f64 * 0.77);
            assert!(a > -PI && a <= PI);
        }
    }

    #[test]
    fn compose_then_invert_is_identity() {
        let poses = [
            Pose2::new(1.0, 2.0, 0.3),
            Pose2::new(-4.5, 0.25, -2.9),
            Pose2::new(100.0, -7.0, PI),
        ];
        for p in &poses {
            assert!(close(&p.compose(&p.inverse()), &Pose2::IDENTITY));
            assert!(close(&p.inverse().compose(p), &Pose2::IDENTITY));
            for q in &poses {
                // relative then compose returns the target
                assert!(close(&p.compose(&p.relative(q)), q));
            }
        }
    }

    #[test]
    fn compose_by_hand() {
        // Robot at (1, 1) facing +y; one metre forward and a quarter turn left.
        let a = Pose2::new(1.0, 1.0, PI / 2.0);
        let b = Pose2::new(1.0, 0.0, PI / 2.0);
        let c = a.compose(&b);
        assert!(close(&c, &Pose2::new(1.0, 2.0, PI)));
    }
}
