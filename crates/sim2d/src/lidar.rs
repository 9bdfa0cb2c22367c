//! 2D lidar models: beam geometry, range limits, rate and Gaussian range noise.

use crate::error::SimError;
use crate::fan::BeamFan;
use crate::pose::Pose2;
use crate::rng::Pcg32;
use crate::world::World;

/// A 2D laser scanner.
///
/// Beam `k` points at `angle_min + k * angle_increment` radians in the laser frame, which sits at
/// `offset` on the robot. A beam whose true range is outside `[range_min, range_max]` metres, or
/// whose noisy range falls outside it, reports `+inf` ("no return"). Ranges are taken at the
/// instant of the scan (no motion distortion within a sweep).
#[derive(Clone, Debug, PartialEq)]
pub struct LidarSpec {
    /// Preset name (`"lds01"`, `"utm30lx"`, or free text).
    pub name: String,
    /// Angle of the first beam, radians.
    pub angle_min: f64,
    /// Angle between consecutive beams, radians.
    pub angle_increment: f64,
    /// Number of beams.
    pub count: usize,
    /// Smallest reported range, metres.
    pub range_min: f64,
    /// Largest reported range, metres.
    pub range_max: f64,
    /// Scan rate, Hz.
    pub rate_hz: f64,
    /// Standard deviation of the additive Gaussian range noise, metres (0 = exact ranges).
    pub range_noise_std: f64,
    /// Laser pose on the robot (metres, radians); the robot centre by default.
    pub offset: Pose2,
}

impl LidarSpec {
    /// ROBOTIS LDS-01 (HLS-LFCD2) of the TurtleBot3, as in `turtlebot3_gazebo`'s Burger model:
    /// 360 beams at 1° from 0 rad, 0.12–3.5 m, 5 Hz, Gaussian noise σ = 0.01 m.
    pub fn lds01() -> Self {
        Self {
            name: "lds01".into(),
            angle_min: 0.0,
            angle_increment: 1f64.to_radians(),
            count: 360,
            range_min: 0.12,
            range_max: 3.5,
            rate_hz: 5.0,
            range_noise_std: 0.01,
            offset: Pose2::default(),
        }
    }

    /// Hokuyo UTM-30LX: 1081 beams at 0.25° over 270° (from −135°), 0.1–30 m, 40 Hz. σ = 0.01 m,
    /// so that ±3σ matches the datasheet's ±30 mm accuracy (0.1–10 m).
    pub fn utm30lx() -> Self {
        Self {
            name: "utm30lx".into(),
            angle_min: -135f64.to_radians(),
            angle_increment: 0.25f64.to_radians(),
            count: 1081,
            range_min: 0.1,
            range_max: 30.0,
            rate_hz: 40.0,
            range_noise_std: 0.01,
            offset: Pose2::default(),
        }
    }

    /// A preset by name: `"lds01"` or `"utm30lx"`.
    pub fn preset(name: &str) -> Result<Self, SimError> {
        match name {
            "lds01" => Ok(Self::lds01()),
            "utm30lx" => Ok(Self::utm30lx()),
            other => Err(SimError::UnknownPreset(format!(
                "lidar '{other}'; presets: lds01, utm30lx"
            ))),
        }
    }

    /// Checks that every parameter is in range.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |m: &str| Err(SimError::InvalidParameter(format!("lidar: {m}")));
        if self.count == 0 {
            return bad("count must be >= 1");
        }
        if !self.angle_min.is_finite()
            || !self.angle_increment.is_finite()
            || self.angle_increment == 0.0
        {
            return bad("angle_min and a non-zero angle_increment (radians) must be finite");
        }
        if self.angle_increment.abs() * (self.count - 1) as f64 > std::f64::consts::TAU + 1e-9 {
            return bad("the beams cover more than 360 degrees");
        }
        if !(self.range_min >= 0.0 && self.range_max > self.range_min && self.range_max.is_finite())
        {
            return bad("need 0 <= range_min < range_max < inf (metres)");
        }
        if !(self.rate_hz > 0.0 && self.rate_hz.is_finite()) {
            return bad("rate_hz must be > 0");
        }
        if !(self.range_noise_std >= 0.0 && self.range_noise_std.is_finite()) {
            return bad(&format!(
                "range_noise_std must be >= 0 metres, got {}",
                self.range_noise_std
            ));
        }
        if !(self.offset.x.is_finite()
            && self.offset.y.is_finite()
            && self.offset.theta.is_finite())
        {
            return bad("offset must be finite");
        }
        Ok(())
    }

    /// Beam angles in the laser frame, radians.
    pub fn angles(&self) -> Vec<f64> {
        (0..self.count)
            .map(|k| self.angle_min + k as f64 * self.angle_increment)
            .collect()
    }

    /// The laser's pose in the world for a robot at `robot`.
    pub fn laser_pose(&self, robot: &Pose2) -> Pose2 {
        robot.compose(&self.offset)
    }

    /// The beam directions of this lidar (build once, scan many times).
    pub fn beam_fan(&self) -> BeamFan {
        BeamFan::new(self.angle_min, self.angle_increment, self.count)
    }

    /// Simulates one scan from a robot at `robot` into `ranges` (`count` values, metres), with
    /// noise drawn from `rng` (one draw per beam, whether it returns or not, so the noise of a
    /// beam does not depend on the geometry). `fan` must be [`LidarSpec::beam_fan`].
    ///
    /// # Panics
    /// If `ranges` or `fan` do not have `count` beams.
    pub fn scan_with_fan(
        &self,
        world: &World,
        fan: &BeamFan,
        robot: &Pose2,
        rng: &mut Pcg32,
        ranges: &mut [f32],
    ) {
        assert_eq!(
            ranges.len(),
            self.count,
            "ranges buffer has the wrong length"
        );
        let mut distances = vec![0.0; self.count];
        world.cast_fan(&self.laser_pose(robot), fan, self.range_max, &mut distances);
        for (out, d) in ranges.iter_mut().zip(distances) {
            let noise = rng.normal(self.range_noise_std);
            let r = d + noise;
            *out = if d >= self.range_min && r >= self.range_min && r < self.range_max {
                r as f32
            } else {
                f32::INFINITY
            };
        }
    }

    /// Simulates one scan into `ranges` (see [`LidarSpec::scan_with_fan`]).
    pub fn scan_into(&self, world: &World, robot: &Pose2, rng: &mut Pcg32, ranges: &mut [f32]) {
        self.scan_with_fan(world, &self.beam_fan(), robot, rng, ranges);
    }

    /// Simulates one scan (see [`LidarSpec::scan_into`]).
    pub fn scan(&self, world: &World, robot: &Pose2, rng: &mut Pcg32) -> Vec<f32> {
        let mut ranges = vec![0.0; self.count];
        self.scan_into(world, robot, rng, &mut ranges);
        ranges
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_bad_specs_do_not() {
        for name in ["lds01", "utm30lx"] {
            let spec = LidarSpec::preset(name).unwrap();
            spec.validate().unwrap();
            assert!(
                (spec.angles()[spec.count - 1] - spec.angle_min).abs() <= std::f64::consts::TAU
            );
        }
        assert!(LidarSpec::preset("kinect").is_err());
        let mut two_turns = LidarSpec::lds01();
        two_turns.count = 720;
        assert!(two_turns.validate().is_err());
        let mut still = LidarSpec::lds01();
        still.angle_increment = 0.0;
        assert!(still.validate().is_err());
        let mut inverted = LidarSpec::lds01();
        inverted.range_min = 4.0;
        assert!(inverted.validate().is_err());
    }
}
