//! How far apart the particles are: the spread of their poses, a filter-health figure next to
//! the effective sample size. A particle cloud narrower than the drift it has to absorb cannot
//! close a loop whatever the weights do.

use crate::pose::{wrap_angle, Pose2};

/// `(position_m, heading_rad)` of poses with normalised `weights`: the standard deviation of
/// the positions along their widest axis (square root of the weighted position covariance's
/// larger eigenvalue), and the weighted standard deviation of the headings, taken as wrapped
/// differences from the first pose's heading. Zero for one pose.
pub fn pose_spread(poses: &[Pose2], weights: &[f64]) -> (f64, f64) {
    debug_assert_eq!(poses.len(), weights.len());
    let Some(first) = poses.first() else {
        return (0.0, 0.0);
    };
    let total: f64 = weights.iter().sum();
    if total.is_nan() || total <= 0.0 {
        return (0.0, 0.0);
    }
    // Offsets from the first pose: identical poses give exactly zero, with no cancellation.
    let offset = |p: &Pose2| {
        (
            p.x - first.x,
            p.y - first.y,
            wrap_angle(p.theta - first.theta),
        )
    };
    let (mut mx, mut my, mut mt) = (0.0, 0.0, 0.0);
    for (p, w) in poses.iter().zip(weights) {
        let (ox, oy, ot) = offset(p);
        mx += w * ox;
        my += w * oy;
        mt += w * ot;
    }
    (mx, my, mt) = (mx / total, my / total, mt / total);
    let (mut sxx, mut syy, mut sxy, mut stt) = (0.0, 0.0, 0.0, 0.0);
    for (p, w) in poses.iter().zip(weights) {
        let (ox, oy, ot) = offset(p);
        let (dx, dy, dt) = (ox - mx, oy - my, ot - mt);
        sxx += w * dx * dx;
        syy += w * dy * dy;
        sxy += w * dx * dy;
        stt += w * dt * dt;
    }
    (sxx, syy, sxy, stt) = (sxx / total, syy / total, sxy / total, stt / total);
    let half_trace = 0.5 * (sxx + syy);
    let largest = half_trace + (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
    (largest.max(0.0).sqrt(), stt.max(0.0).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_poses_on_a_diagonal() {
        // Equal weights, 2√2 m apart along the diagonal: each is √2 m from the mean, so the
        // widest axis has std √2 m and the other none. Headings ±0.1 rad: std 0.1 rad.
        let poses = [Pose2::new(1.0, 1.0, 0.1), Pose2::new(-1.0, -1.0, -0.1)];
        let (pos, head) = pose_spread(&poses, &[0.5, 0.5]);
        assert!((pos - 2f64.sqrt()).abs() < 1e-12, "{pos}");
        assert!((head - 0.1).abs() < 1e-12, "{head}");
    }

    #[test]
    fn weights_and_the_angle_wrap_count() {
        // Headings on either side of ±π are 0.2 rad apart, not 2π − 0.2.
        let pi = std::f64::consts::PI;
        let poses = [
            Pose2::new(0.0, 0.0, pi - 0.1),
            Pose2::new(0.0, 3.0, -pi + 0.1),
        ];
        // Weights 0.75 / 0.25: position std √(0.75·0.25)·3 m, heading √(0.75·0.25)·0.2 rad.
        let (pos, head) = pose_spread(&poses, &[0.75, 0.25]);
        let k = (0.75f64 * 0.25).sqrt();
        assert!((pos - 3.0 * k).abs() < 1e-12, "{pos}");
        assert!((head - 0.2 * k).abs() < 1e-9, "{head}");
        assert_eq!(pose_spread(&poses[..1], &[1.0]), (0.0, 0.0));
        // Identical poses (as after the first scan): exactly zero, whatever the weights.
        let same = [Pose2::new(12.345, -6.789, 2.5); 3];
        assert_eq!(pose_spread(&same, &[0.2, 0.3, 0.5]), (0.0, 0.0));
    }
}
