//! Fixed-interval smoothing of one particle's trajectory.
//!
//! The filter's processed poses are scan-matched (and, for `fusion`, drawn from the fused
//! proposal), so each carries a small independent error; odometry between two nearby steps
//! is more precise than that, but drifts over distance. The smoother finds the trajectory
//! that best agrees with both, by least squares over the chain of every step:
//!
//! - a prior at each processed step `k`: `X_k ≈ P_k`, standard deviations
//!   `pose_std_xy` (m) and `pose_std_theta` (rad);
//! - an odometry edge between consecutive steps: `X_i⁻¹ ⊕ X_{i+1} ≈ O_i⁻¹ ⊕ O_{i+1}`, whose
//!   variance grows with the motion `m` between them (path length in metres plus
//!   `metres_per_radian` × rotation in radians): `odom_std_xy² · m` and `odom_std_theta² · m`
//!   (a random walk, so the variance over a stretch does not depend on how it is split into
//!   steps).
//!
//! The first processed pose defines the map frame (it is the filter's initial pose), so it is
//! held fixed.
//!
//! The normal equations are block tridiagonal (3 × 3 blocks), solved exactly in O(n) per
//! Gauss–Newton iteration; a few iterations from the interpolated trajectory converge.

use nalgebra::{Matrix3, Vector3};

use crate::pose::{wrap_angle, Pose2};
use crate::trajectory::step_motion;

/// Motion added to every odometry edge (metres), so a standing robot's edges stay finite.
const MIN_MOTION: f64 = 1e-4;
/// Gauss–Newton stops when no pose moves more than this (m or rad).
const CONVERGED: f64 = 1e-9;
const MAX_ITERATIONS: usize = 10;
/// Halvings of a Gauss–Newton step tried before the iteration stops.
const MAX_HALVINGS: usize = 30;
/// A step may raise the cost by this fraction (rounding near the optimum) and still count.
const COST_SLACK: f64 = 1e-9;

/// The smoother's noise model; see the module documentation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SmootherNoise {
    /// Standard deviation of a processed pose's x and y, metres.
    pub pose_std_xy: f64,
    /// Standard deviation of a processed pose's heading, radians.
    pub pose_std_theta: f64,
    /// Odometry's translational error, metres per √(metre of motion).
    pub odom_std_xy: f64,
    /// Odometry's heading error, radians per √(metre of motion).
    pub odom_std_theta: f64,
    /// Exchange rate of rotation into motion, metres per radian.
    pub metres_per_radian: f64,
}

/// Smooths the trajectory `init` (one pose per step, e.g. the interpolated trajectory).
/// `processed[k]` is the filter's pose at processed step `k` (`None` elsewhere; at least one
/// step must be processed, or `init` is returned unchanged); `odom` is every step's odometry.
pub fn smooth(
    processed: &[Option<Pose2>],
    odom: &[Pose2],
    init: &[Pose2],
    noise: &SmootherNoise,
) -> Vec<Pose2> {
    let n = init.len();
    assert!(
        processed.len() == n && odom.len() == n,
        "one entry per step"
    );
    if n < 2 || processed.iter().all(|p| p.is_none()) {
        return init.to_vec();
    }
    let edges: Vec<Edge> = (0..n - 1)
        .map(|i| Edge::new(&odom[i], &odom[i + 1], noise))
        .collect();
    let prior = Vector3::new(
        1.0 / noise.pose_std_xy.powi(2),
        1.0 / noise.pose_std_xy.powi(2),
        1.0 / noise.pose_std_theta.powi(2),
    );
    let mut x = init.to_vec();
    let mut current = cost(&x, processed, &edges, &prior);
    if !current.is_finite() {
        return x;
    }
    for _ in 0..MAX_ITERATIONS {
        let Some(dx) = gauss_newton_step(&x, processed, &edges, &prior) else {
            break;
        };
        // Backtracking: the full step, or the largest halving of it that does not raise the
        // cost, so ill-conditioned settings cannot make the iteration diverge.
        let mut fraction = 1.0;
        let mut accepted = None;
        for _ in 0..MAX_HALVINGS {
            let trial: Vec<Pose2> = x
                .iter()
                .zip(&dx)
                .map(|(p, d)| Pose2 {
                    x: p.x + fraction * d[0],
                    y: p.y + fraction * d[1],
                    theta: wrap_angle(p.theta + fraction * d[2]),
                })
                .collect();
            let c = cost(&trial, processed, &edges, &prior);
            if c.is_finite() && c <= current + COST_SLACK * current.max(1.0) {
                accepted = Some((trial, c));
                break;
            }
            fraction *= 0.5;
        }
        let Some((trial, c)) = accepted else {
            break;
        };
        let largest = dx.iter().map(|d| d.amax()).fold(0.0, f64::max) * fraction;
        x = trial;
        current = c;
        if largest < CONVERGED {
            break;
        }
    }
    x
}

/// The least-squares cost at `x`: the priors' and the odometry edges' weighted squared
/// residuals.
fn cost(x: &[Pose2], processed: &[Option<Pose2>], edges: &[Edge], prior: &Vector3<f64>) -> f64 {
    let mut total = 0.0;
    for (xi, p) in x.iter().zip(processed) {
        if let Some(p) = p {
            let e = Vector3::new(xi.x - p.x, xi.y - p.y, wrap_angle(xi.theta - p.theta));
            total += prior.dot(&e.component_mul(&e));
        }
    }
    for (i, edge) in edges.iter().enumerate() {
        let (e, _, _) = edge_linearised(&x[i], &x[i + 1], &edge.z);
        total += edge.info.dot(&e.component_mul(&e));
    }
    total
}

/// One odometry edge: the measured relative pose and its information (inverse variance) in
/// x, y, theta of the edge's frame.
struct Edge {
    z: Pose2,
    info: Vector3<f64>,
}

impl Edge {
    fn new(a: &Pose2, b: &Pose2, noise: &SmootherNoise) -> Self {
        let z = a.relative(b);
        let motion = step_motion(&z, noise.metres_per_radian) + MIN_MOTION;
        let vxy = noise.odom_std_xy.powi(2) * motion;
        let vt = noise.odom_std_theta.powi(2) * motion;
        Self {
            z,
            info: Vector3::new(1.0 / vxy, 1.0 / vxy, 1.0 / vt),
        }
    }
}

/// The Gauss–Newton increment at `x`, or `None` if the system is singular.
fn gauss_newton_step(
    x: &[Pose2],
    processed: &[Option<Pose2>],
    edges: &[Edge],
    prior: &Vector3<f64>,
) -> Option<Vec<Vector3<f64>>> {
    let n = x.len();
    let mut diag = vec![Matrix3::<f64>::zeros(); n];
    let mut upper = vec![Matrix3::<f64>::zeros(); n - 1];
    let mut rhs = vec![Vector3::<f64>::zeros(); n];
    let mut anchor = None;
    for (i, p) in processed.iter().enumerate() {
        if let Some(p) = p {
            let e = Vector3::new(x[i].x - p.x, x[i].y - p.y, wrap_angle(x[i].theta - p.theta));
            anchor.get_or_insert((i, -e));
            diag[i] += Matrix3::from_diagonal(prior);
            rhs[i] -= prior.component_mul(&e);
        }
    }
    for (i, edge) in edges.iter().enumerate() {
        let (e, a, b) = edge_linearised(&x[i], &x[i + 1], &edge.z);
        let omega = Matrix3::from_diagonal(&edge.info);
        let at_o = a.transpose() * omega;
        let bt_o = b.transpose() * omega;
        diag[i] += at_o * a;
        diag[i + 1] += bt_o * b;
        upper[i] += at_o * b;
        rhs[i] -= at_o * e;
        rhs[i + 1] -= bt_o * e;
    }
    // The anchor's increment is fixed (back onto its pose): its row becomes the identity, and
    // its coupling to the neighbours moves to their right-hand sides.
    if let Some((a, d)) = anchor {
        diag[a] = Matrix3::identity();
        rhs[a] = d;
        if a + 1 < n {
            rhs[a + 1] -= upper[a].transpose() * d;
            upper[a] = Matrix3::zeros();
        }
        if a > 0 {
            rhs[a - 1] -= upper[a - 1] * d;
            upper[a - 1] = Matrix3::zeros();
        }
    }
    solve_block_tridiagonal(diag, &upper, rhs)
}

/// The residual of edge `z` between poses `xi` and `xj`, and its Jacobians with respect to
/// `xi` and `xj`: `e = (R_z^T (R_i^T (t_j − t_i) − t_z), θ_j − θ_i − θ_z)`.
fn edge_linearised(
    xi: &Pose2,
    xj: &Pose2,
    z: &Pose2,
) -> (Vector3<f64>, Matrix3<f64>, Matrix3<f64>) {
    let (si, ci) = xi.theta.sin_cos();
    let (sz, cz) = z.theta.sin_cos();
    let (dx, dy) = (xj.x - xi.x, xj.y - xi.y);
    // The step in xi's frame, then its difference from z in z's frame.
    let (lx, ly) = (ci * dx + si * dy, -si * dx + ci * dy);
    let (ux, uy) = (lx - z.x, ly - z.y);
    let e = Vector3::new(
        cz * ux + sz * uy,
        -sz * ux + cz * uy,
        wrap_angle(xj.theta - xi.theta - z.theta),
    );
    // M = R_z^T R_i^T; the derivative of R_i^T (t_j − t_i) by θ_i is (ly, −lx).
    let (m00, m01, m10, m11) = (
        cz * ci - sz * si,
        cz * si + sz * ci,
        -sz * ci - cz * si,
        -sz * si + cz * ci,
    );
    let (dlx, dly) = (ly, -lx);
    let d0 = cz * dlx + sz * dly;
    let d1 = -sz * dlx + cz * dly;
    let a = Matrix3::new(-m00, -m01, d0, -m10, -m11, d1, 0.0, 0.0, -1.0);
    let b = Matrix3::new(m00, m01, 0.0, m10, m11, 0.0, 0.0, 0.0, 1.0);
    (e, a, b)
}

/// Solves the symmetric block-tridiagonal system with diagonal blocks `diag`, blocks
/// `upper[i]` at (i, i+1) (and their transposes below), right-hand side `rhs`.
fn solve_block_tridiagonal(
    mut diag: Vec<Matrix3<f64>>,
    upper: &[Matrix3<f64>],
    mut rhs: Vec<Vector3<f64>>,
) -> Option<Vec<Vector3<f64>>> {
    let n = diag.len();
    let mut inv = Vec::with_capacity(n);
    inv.push(diag[0].try_inverse()?);
    for i in 1..n {
        let l = upper[i - 1].transpose() * inv[i - 1];
        diag[i] -= l * upper[i - 1];
        let carried = l * rhs[i - 1];
        rhs[i] -= carried;
        inv.push(diag[i].try_inverse()?);
    }
    let mut out = vec![Vector3::zeros(); n];
    out[n - 1] = inv[n - 1] * rhs[n - 1];
    for i in (0..n - 1).rev() {
        out[i] = inv[i] * (rhs[i] - upper[i] * out[i + 1]);
    }
    if out.iter().all(|v| v.iter().all(|c| c.is_finite())) {
        Some(out)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 101 poses 0.3 m apart along a circle of 3 m radius, heading along it.
    fn curve() -> Vec<Pose2> {
        (0..101)
            .map(|i| {
                let t = i as f64 * 0.1;
                Pose2::new(t.sin() * 3.0, (1.0 - t.cos()) * 3.0, t)
            })
            .collect()
    }

    /// The interpolated trajectory the filter would hand to the smoother (stamps 0, 1, 2 s…).
    fn interpolated(processed: &[Option<Pose2>], odom: &[Pose2]) -> Vec<Pose2> {
        let stamps: Vec<f64> = (0..odom.len()).map(|i| i as f64).collect();
        crate::trajectory::fill_steps(
            processed,
            odom,
            &stamps,
            2.0,
            crate::trajectory::Between::Interpolated,
        )
    }

    fn noise() -> SmootherNoise {
        SmootherNoise {
            pose_std_xy: 0.01,
            pose_std_theta: 0.005,
            odom_std_xy: 0.01,
            odom_std_theta: 0.0175,
            metres_per_radian: 2.0,
        }
    }

    #[test]
    fn consistent_input_is_left_alone() {
        // Processed poses exactly where odometry says: nothing to correct.
        let odom: Vec<Pose2> = (0..20)
            .map(|i| Pose2::new(0.1 * i as f64, 0.02 * i as f64, 0.03 * i as f64))
            .collect();
        let processed: Vec<Option<Pose2>> = odom
            .iter()
            .enumerate()
            .map(|(i, p)| (i % 5 == 0).then_some(*p))
            .collect();
        let out = smooth(&processed, &odom, &odom, &noise());
        for (a, b) in out.iter().zip(&odom) {
            assert!(a.distance(b) < 1e-9 && (a.theta - b.theta).abs() < 1e-9);
        }
    }

    #[test]
    fn the_second_pose_settles_between_its_prior_and_odometry() {
        // Straight line along x, odometry exact (1 m between the two processed steps). The
        // first pose is the anchor (held at y = 0); the second's prior says y = −3 cm, and
        // odometry says y = 0. Least squares puts it at −3 cm · σ_e² / (σ_e² + σ_p²), with
        // σ_e² = σ_o² · (1 m + MIN_MOTION) and σ_p² = (1 cm)²: −1.5 cm.
        let odom = [Pose2::IDENTITY, Pose2::new(1.0, 0.0, 0.0)];
        let processed = [Some(Pose2::IDENTITY), Some(Pose2::new(1.0, -0.03, 0.0))];
        let init = [processed[0].unwrap(), processed[1].unwrap()];
        let mut nz = noise();
        // Rotation stiff, so the answer is a pure y shift (no turn to explain the offset).
        nz.odom_std_theta = 1e-6;
        nz.pose_std_theta = 1e-6;
        let out = smooth(&processed, &odom, &init, &nz);
        let ve = 1e-4 * (1.0 + MIN_MOTION);
        let expected = -0.03 * ve / (ve + 1e-4);
        assert!(
            (out[1].y - expected).abs() < 1e-6,
            "y = {}, expected {expected}",
            out[1].y
        );
        assert_eq!(out[0], Pose2::IDENTITY, "the anchor moved");
    }

    #[test]
    fn ill_conditioned_noise_never_raises_the_cost() {
        // Odometry that drifts from the processed poses, smoothed with absurd noise values
        // (odometry trusted 1e5 times more than the poses, or not at all): the iteration may
        // stop early but must not diverge (it used to run off by 1e10 m and more).
        let truth = curve();
        let odom: Vec<Pose2> = truth
            .iter()
            .map(|p| Pose2::new(1.05 * p.x, 1.05 * p.y, 1.1 * p.theta))
            .collect();
        let processed: Vec<Option<Pose2>> = truth
            .iter()
            .enumerate()
            .map(|(i, p)| (i % 5 == 0).then_some(*p))
            .collect();
        let init = interpolated(&processed, &odom);
        for (xy, theta) in [(1e-7, 0.0175), (1e-30, 0.0175), (0.01, 100.0), (0.01, 1e20)] {
            let n = SmootherNoise {
                odom_std_xy: xy,
                odom_std_theta: theta,
                ..noise()
            };
            let out = smooth(&processed, &odom, &init, &n);
            let far = out
                .iter()
                .zip(&init)
                .map(|(a, b)| a.distance(b))
                .fold(0.0, f64::max);
            assert!(
                far.is_finite() && far < 5.0,
                "{xy} / {theta}: moved {far} m"
            );
        }
    }

    #[test]
    fn noisy_processed_poses_get_closer_to_the_truth() {
        // The truth drives a curve; odometry is exact in the short run but drifts by a
        // scale error; processed poses every 5 steps are the truth plus alternating ±1.5 cm.
        let truth = curve();
        let odom: Vec<Pose2> = truth
            .iter()
            .map(|p| Pose2::new(1.01 * p.x, 1.01 * p.y, p.theta))
            .collect();
        let processed: Vec<Option<Pose2>> = truth
            .iter()
            .enumerate()
            .map(|(i, p)| {
                (i % 5 == 0).then(|| {
                    let s = if (i / 5) % 2 == 0 { 0.015 } else { -0.015 };
                    Pose2::new(p.x + s, p.y - s, p.theta + s / 3.0)
                })
            })
            .collect();
        let init = interpolated(&processed, &odom);
        let out = smooth(&processed, &odom, &init, &noise());
        let err = |traj: &[Pose2]| -> f64 {
            traj.iter()
                .zip(&truth)
                .map(|(a, b)| a.distance(b))
                .sum::<f64>()
                / truth.len() as f64
        };
        assert!(
            err(&out) < 0.6 * err(&init),
            "smoothed {} against interpolated {}",
            err(&out),
            err(&init)
        );
    }

    #[test]
    fn without_processed_steps_nothing_changes() {
        let odom = [Pose2::IDENTITY, Pose2::new(1.0, 0.0, 0.0)];
        let out = smooth(&[None, None], &odom, &odom, &noise());
        assert_eq!(out, odom.to_vec());
    }
}
