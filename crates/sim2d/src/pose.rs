//! Planar poses in double precision; the simulator's one angle wrap.
//!
//! The SLAM crate has a pose type of its own (`src/pose.rs`) on purpose: the simulator is the
//! ground truth that crate is tested against, so the two share no code, and a bug in one
//! cannot hide the same bug in the other.

use std::f64::consts::PI;

/// Wraps an angle to `(-π, π]` radians.
pub fn wrap_angle(angle: f64) -> f64 {
    let mut a = angle % (2.0 * PI);
    if a > PI {
        a -= 2.0 * PI;
    } else if a <= -PI {
        a += 2.0 * PI;
    }
    a
}

/// A planar pose: position `(x, y)` in metres and heading `theta` in radians (counter-clockwise
/// from the world x axis).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pose2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians, wrapped to `(-π, π]` by the operations of this type.
    pub theta: f64,
}

impl Pose2 {
    /// A pose from its parts (metres, metres, radians); the angle is wrapped.
    pub fn new(x: f64, y: f64, theta: f64) -> Self {
        Self {
            x,
            y,
            theta: wrap_angle(theta),
        }
    }

    /// `self ⊕ other`: `other` (expressed in the frame of `self`) in the frame `self` lives in.
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(
            self.x + c * other.x - s * other.y,
            self.y + s * other.x + c * other.y,
            self.theta + other.theta,
        )
    }

    /// The point `(x, y)` given in the frame of this pose, in the frame this pose lives in.
    pub fn transform_point(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    /// Euclidean distance between the positions of two poses, metres.
    pub fn distance(&self, other: &Pose2) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// `[x, y, theta]`.
    pub fn to_array(&self) -> [f64; 3] {
        [self.x, self.y, self.theta]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_range() {
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.5) - 0.5).abs() < 1e-15);
        assert!((wrap_angle(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
    }

    #[test]
    fn compose_translates_in_the_rotated_frame() {
        let a = Pose2::new(1.0, 2.0, PI / 2.0);
        let b = a.compose(&Pose2::new(1.0, 0.0, 0.0));
        assert!((b.x - 1.0).abs() < 1e-12 && (b.y - 3.0).abs() < 1e-12);
    }
}
