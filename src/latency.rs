//! Scan latency: a laser scan stamped `t` was taken at `t − latency`, so the odometry pose
//! that belongs to it is the odometry at that earlier time.
//!
//! A SICK LMS on a 38.4 kbaud serial line needs about 0.1 s to send a 180-reading scan
//! (≈ 370 bytes at 3840 bytes/s), and a driver that stamps the scan when the message is
//! complete stamps it that late; odometry read at the stamp is then ahead of the scan by the
//! robot's motion in that time, up to a few degrees while turning.
//!
//! [`OdometryDelay`] keeps the odometry readings of the last `latency` seconds and
//! interpolates them at `t − latency` (linearly in x, y and the wrapped heading). Before the
//! first reading it holds the first pose.

use std::collections::VecDeque;

use crate::pose::Pose2;

/// Odometry at each scan's acquisition time, from the readings given with earlier scans.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct OdometryDelay {
    latency: f64,
    /// `(stamp s, odometry)` of recent readings, oldest first; the oldest is at or before the
    /// last query time (or is the very first reading).
    history: VecDeque<(f64, Pose2)>,
}

impl OdometryDelay {
    /// `latency` in seconds (>= 0; 0 passes every reading through unchanged).
    pub fn new(latency: f64) -> Self {
        Self {
            latency,
            history: VecDeque::new(),
        }
    }

    /// The last reading recorded, `(stamp s, odometry)`; `None` before the first one or
    /// without a latency (readings then pass through unrecorded).
    pub fn last_reading(&self) -> Option<(f64, Pose2)> {
        self.history.back().copied()
    }

    /// Records the reading `odom` taken at `stamp` (seconds, non-decreasing) and returns the
    /// odometry at `stamp − latency`.
    pub fn at_scan(&mut self, stamp: f64, odom: Pose2) -> Pose2 {
        if self.latency <= 0.0 {
            return odom;
        }
        // A reading at the same stamp as the last one replaces it: with no time between them
        // there is nothing to look back through, and keeping both would hold the odometry at
        // the first reading for as long as the stamps do not advance.
        if self.history.back().is_some_and(|(t, _)| *t == stamp) {
            self.history.pop_back();
        }
        self.history.push_back((stamp, odom));
        let query = stamp - self.latency;
        // Drop readings no longer needed: keep the last one at or before `query`.
        while self.history.len() > 1 && self.history[1].0 <= query {
            self.history.pop_front();
        }
        let (t0, a) = self.history[0];
        if query <= t0 || self.history.len() == 1 {
            return a;
        }
        let (t1, b) = self.history[1];
        let f = if t1 > t0 {
            ((query - t0) / (t1 - t0)).clamp(0.0, 1.0)
        } else {
            1.0
        };
        a.interpolate(&b, f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stamps_that_do_not_advance_do_not_freeze_the_odometry() {
        let mut d = OdometryDelay::new(0.1);
        d.at_scan(0.0, Pose2::new(0.0, 0.0, 0.0));
        let mut last = Pose2::IDENTITY;
        for i in 1..50 {
            last = d.at_scan(1.0, Pose2::new(0.1 * i as f64, 0.0, 0.0));
        }
        // At 0.9 s: nine tenths of the way from the reading at 0 s to the latest at 1 s.
        assert!((last.x - 0.9 * 4.9).abs() < 1e-12, "{last:?}");
        assert_eq!(d.history.len(), 2);
    }

    #[test]
    fn zero_latency_passes_through() {
        let mut d = OdometryDelay::new(0.0);
        let p = Pose2::new(1.0, 2.0, 0.3);
        assert_eq!(d.at_scan(5.0, p), p);
    }

    #[test]
    fn interpolates_between_the_readings_around_the_earlier_time() {
        // Readings every 0.2 s along x at 1 m/s, turning 0.5 rad/s; latency 0.05 s.
        let mut d = OdometryDelay::new(0.05);
        let first = d.at_scan(0.0, Pose2::new(0.0, 0.0, 0.0));
        assert_eq!(first, Pose2::new(0.0, 0.0, 0.0)); // nothing earlier: held
        let p = d.at_scan(0.2, Pose2::new(0.2, 0.0, 0.1));
        // 0.15 s: three quarters of the way from the first reading to the second.
        assert!((p.x - 0.15).abs() < 1e-12 && (p.theta - 0.075).abs() < 1e-12);
        let p = d.at_scan(0.4, Pose2::new(0.4, 0.0, 0.2));
        assert!((p.x - 0.35).abs() < 1e-12 && (p.theta - 0.175).abs() < 1e-12);
    }

    #[test]
    fn latency_longer_than_the_reading_interval_reaches_back() {
        let mut d = OdometryDelay::new(0.25);
        let mut last = Pose2::IDENTITY;
        for i in 0..6 {
            last = d.at_scan(0.1 * i as f64, Pose2::new(i as f64, 0.0, 0.0));
        }
        // Query 0.25 s: half way between the readings at 0.2 s (x = 2) and 0.3 s (x = 3).
        assert!((last.x - 2.5).abs() < 1e-9, "{last:?}");
    }

    #[test]
    fn heading_interpolates_across_pi() {
        let mut d = OdometryDelay::new(0.5);
        d.at_scan(0.0, Pose2::new(0.0, 0.0, 3.1));
        let p = d.at_scan(1.0, Pose2::new(0.0, 0.0, -3.1));
        // Half way along the short way round: ±π.
        assert!((p.theta.abs() - std::f64::consts::PI).abs() < 1e-9, "{p:?}");
    }

    #[test]
    fn a_repeated_stamp_takes_the_latest_reading_at_that_stamp() {
        let mut d = OdometryDelay::new(0.1);
        d.at_scan(0.0, Pose2::new(0.0, 0.0, 0.0));
        d.at_scan(1.0, Pose2::new(1.0, 0.0, 0.0));
        let p = d.at_scan(1.0, Pose2::new(2.0, 0.0, 0.0));
        // Query 0.9 s lies between 0.0 s and the latest reading stamped 1.0 s.
        assert!((p.x - 1.8).abs() < 1e-12, "{p:?}");
    }
}
