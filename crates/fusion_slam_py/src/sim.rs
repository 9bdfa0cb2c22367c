//! Python bindings for the simulator (`crates/sim2d`): `_core.Simulator`.
//!
//! Thin: argument conversion, errors as `ValueError` / `TypeError`, the GIL released around
//! simulation, ray casting and rasterisation. The typed wrapper is `fusion_slam.sim`.

use std::sync::Arc;

use numpy::ndarray::{Array1, Array2};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyInt};

use sim2d::{
    FollowerConfig, Frame, LidarSpec, OdometryNoise, Pose2, RobotParams, Route, RouteRun,
    SimConfig, Simulator, TrueGrid, World,
};

use crate::error::{guarded, sim_err, sim_err_in};

/// Runs `f` without the GIL; a panic becomes `RuntimeError` instead of aborting.
fn detached<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    py.detach(|| guarded(|| Ok(f())))
}

fn number(value: &Bound<'_, PyAny>, what: &str) -> PyResult<f64> {
    if value.is_instance_of::<PyFloat>() || value.is_instance_of::<PyInt>() {
        if let Ok(v) = value.extract::<f64>() {
            if v.is_finite() {
                return Ok(v);
            }
            return Err(PyValueError::new_err(format!(
                "{what} must be finite, got {v}"
            )));
        }
    }
    Err(PyTypeError::new_err(format!(
        "{what} must be a number, got {}",
        value.get_type().name()?
    )))
}

/// Sets named `f64` fields from a dict of numbers; `what` names the argument in errors.
fn set_fields(d: &Bound<'_, PyDict>, what: &str, fields: &mut [(&str, &mut f64)]) -> PyResult<()> {
    for (k, v) in d.iter() {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("{what} keys must be strings")))?;
        let Some((_, slot)) = fields.iter_mut().find(|(name, _)| *name == key) else {
            let names: Vec<&str> = fields.iter().map(|(name, _)| *name).collect();
            return Err(PyValueError::new_err(format!(
                "unknown {what} key {key:?}; expected {}",
                names.join(", ")
            )));
        };
        **slot = number(&v, &format!("{what}[{key:?}]"))?;
    }
    Ok(())
}

/// `odom_noise`: a float scales the preset's every term; a dict sets terms by name.
fn odometry_noise(value: Option<&Bound<'_, PyAny>>) -> PyResult<OdometryNoise> {
    let mut noise = OdometryNoise::burger_default();
    let Some(value) = value else {
        return Ok(noise);
    };
    if let Ok(d) = value.cast::<PyDict>() {
        set_fields(
            d,
            "odom_noise",
            &mut [
                ("slip_std", &mut noise.slip_std),
                ("left_radius_error", &mut noise.left_radius_error),
                ("right_radius_error", &mut noise.right_radius_error),
                ("separation_error", &mut noise.separation_error),
            ],
        )?;
        noise.validate().map_err(sim_err)?;
        return Ok(noise);
    }
    let factor = number(value, "odom_noise")?;
    if factor < 0.0 {
        return Err(PyValueError::new_err(format!(
            "odom_noise must be >= 0 (a factor on the preset), got {factor}"
        )));
    }
    Ok(noise.scaled(factor))
}

fn follower_config(value: Option<&Bound<'_, PyDict>>) -> PyResult<FollowerConfig> {
    let mut c = FollowerConfig::default();
    if let Some(d) = value {
        set_fields(
            d,
            "controller",
            &mut [
                ("cruise_speed", &mut c.cruise_speed),
                ("max_turn_rate", &mut c.max_turn_rate),
                ("heading_gain", &mut c.heading_gain),
                ("turn_in_place_above", &mut c.turn_in_place_above),
                ("approach_gain", &mut c.approach_gain),
                ("goal_tolerance", &mut c.goal_tolerance),
                ("stall_timeout", &mut c.stall_timeout),
            ],
        )?;
    }
    c.validate().map_err(|e| sim_err_in("controller", e))?;
    Ok(c)
}

fn pose_tuple(p: Pose2) -> (f64, f64, f64) {
    (p.x, p.y, p.theta)
}

fn points_of(points: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 2]>> {
    let a = points.as_array();
    if a.ncols() != 2 {
        return Err(PyValueError::new_err(format!(
            "points must have shape (n, 2), got {:?}",
            a.shape()
        )));
    }
    let pts: Vec<[f64; 2]> = a.rows().into_iter().map(|r| [r[0], r[1]]).collect();
    if !pts.iter().flatten().all(|v| v.is_finite()) {
        return Err(PyValueError::new_err("points must be finite (metres)"));
    }
    Ok(pts)
}

/// The simulator core behind `fusion_slam.sim.Simulator`.
#[pyclass(name = "Simulator", module = "fusion_slam._core")]
pub struct PySimulator {
    sim: Simulator,
    run: Option<RouteRun>,
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (world, robot="burger", lidar="lds01", seed=0, range_noise=None,
                        odom_noise=None, laser_offset=None, controller=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        world: &str,
        robot: &str,
        lidar: &str,
        seed: u64,
        range_noise: Option<f64>,
        odom_noise: Option<&Bound<'_, PyAny>>,
        laser_offset: Option<(f64, f64, f64)>,
        controller: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut config = SimConfig {
            robot: RobotParams::preset(robot).map_err(sim_err)?,
            lidar: LidarSpec::preset(lidar).map_err(sim_err)?,
            odometry: odometry_noise(odom_noise)?,
            follower: follower_config(controller)?,
            seed,
            ..SimConfig::default()
        };
        if let Some(sigma) = range_noise {
            config.lidar.range_noise_std = sigma; // checked with the lidar by Simulator::new
        }
        if let Some((x, y, yaw)) = laser_offset {
            config.lidar.offset = Pose2::new(x, y, yaw);
        }
        let text = world.trim_start();
        let world = detached(py, || {
            if text.starts_with('{') {
                World::from_json(text)
            } else {
                World::builtin(text)
            }
        })?
        .map_err(sim_err)?;
        let sim = Simulator::new(Arc::new(world), config).map_err(sim_err)?;
        Ok(Self { sim, run: None })
    }

    /// Names of the built-in worlds.
    #[staticmethod]
    fn builtin_worlds() -> Vec<&'static str> {
        World::builtin_names().to_vec()
    }

    /// The JSON text of the built-in world `name` (sim2d's `worlds/<name>.json`).
    #[staticmethod]
    fn builtin_world_json(name: &str) -> PyResult<&'static str> {
        World::builtin_json(name).map_err(sim_err)
    }

    /// The world's name.
    #[getter]
    fn world_name(&self) -> String {
        self.sim.world().name().to_string()
    }

    /// The world's `source` attribution as JSON text.
    #[getter]
    fn world_source(&self) -> String {
        self.sim.world().source().to_string()
    }

    /// Spawn pose (x m, y m, yaw rad).
    #[getter]
    fn spawn(&self) -> (f64, f64, f64) {
        pose_tuple(self.sim.world().spawn())
    }

    /// ((min_x, min_y), (max_x, max_y)) of the surfaces, metres.
    #[getter]
    fn bounds(&self) -> ((f64, f64), (f64, f64)) {
        let (lo, hi) = self.sim.world().bounds();
        ((lo[0], lo[1]), (hi[0], hi[1]))
    }

    /// The world's exploration route (waypoints, metres), or None.
    #[getter]
    fn explore_route(&self) -> Option<Vec<(f64, f64)>> {
        self.sim
            .world()
            .route()
            .map(|r| r.iter().map(|p| (p[0], p[1])).collect())
    }

    /// The lidar: a dict of angle_min, angle_increment (rad), count, range_min, range_max (m),
    /// rate_hz, range_noise_std (m), offset (x m, y m, yaw rad), name.
    #[getter]
    fn lidar<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let l = self.sim.lidar();
        let d = PyDict::new(py);
        d.set_item("name", &l.name)?;
        d.set_item("angle_min", l.angle_min)?;
        d.set_item("angle_increment", l.angle_increment)?;
        d.set_item("count", l.count)?;
        d.set_item("range_min", l.range_min)?;
        d.set_item("range_max", l.range_max)?;
        d.set_item("rate_hz", l.rate_hz)?;
        d.set_item("range_noise_std", l.range_noise_std)?;
        d.set_item("offset", pose_tuple(l.offset))?;
        Ok(d)
    }

    /// The robot: a dict of name, wheel_separation, wheel_radius, body_radius (m),
    /// max_linear_speed (m/s), max_angular_speed (rad/s).
    #[getter]
    fn robot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = &self.sim.config().robot;
        let d = PyDict::new(py);
        d.set_item("name", &r.name)?;
        d.set_item("wheel_separation", r.wheel_separation)?;
        d.set_item("wheel_radius", r.wheel_radius)?;
        d.set_item("body_radius", r.body_radius)?;
        d.set_item("max_linear_speed", r.max_linear_speed)?;
        d.set_item("max_angular_speed", r.max_angular_speed)?;
        Ok(d)
    }

    /// The odometry error model: a dict of slip_std (√m), left_radius_error,
    /// right_radius_error, separation_error (relative).
    #[getter]
    fn odom_noise<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let n = &self.sim.config().odometry;
        let d = PyDict::new(py);
        d.set_item("slip_std", n.slip_std)?;
        d.set_item("left_radius_error", n.left_radius_error)?;
        d.set_item("right_radius_error", n.right_radius_error)?;
        d.set_item("separation_error", n.separation_error)?;
        Ok(d)
    }

    /// The seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.sim.config().seed
    }

    /// Physics step, seconds.
    #[getter]
    fn physics_dt(&self) -> f64 {
        self.sim.physics_dt()
    }

    /// Simulated time, seconds.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// True pose now (x m, y m, theta rad).
    #[getter]
    fn truth(&self) -> (f64, f64, f64) {
        pose_tuple(self.sim.truth())
    }

    /// Odometry pose now (x m, y m, theta rad).
    #[getter]
    fn odom(&self) -> (f64, f64, f64) {
        pose_tuple(self.sim.odom())
    }

    /// Resets to time 0 at the spawn pose and starts driving `waypoints` (the world's
    /// exploration route if None) for at most `duration` seconds (until done if None).
    #[pyo3(signature = (waypoints=None, duration=None))]
    fn start(&mut self, waypoints: Option<Vec<(f64, f64)>>, duration: Option<f64>) -> PyResult<()> {
        let route = match waypoints {
            None => Route::Explore,
            Some(w) => Route::Waypoints(w.into_iter().map(|(x, y)| [x, y]).collect()),
        };
        self.sim.reset(None).map_err(sim_err)?;
        self.run = Some(self.sim.start_route(&route, duration).map_err(sim_err)?);
        Ok(())
    }

    /// The next up to `max_frames` frames of the run started by `start`, as arrays
    /// (index (n,) int64, stamp (n,) s, ranges (n, count) float32 m, odom (n, 3),
    /// truth (n, 3), command (n, 2) m/s rad/s); n == 0 once the run is finished.
    #[allow(clippy::type_complexity)]
    fn next_frames<'py>(
        &mut self,
        py: Python<'py>,
        max_frames: usize,
    ) -> PyResult<(
        Bound<'py, PyArray1<i64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
        Bound<'py, PyArray2<f64>>,
    )> {
        let run = self
            .run
            .as_mut()
            .ok_or_else(|| PyValueError::new_err("call start() before next_frames()"))?;
        let sim = &mut self.sim;
        let frames: Vec<Frame> = detached(py, || sim.next_frames(run, max_frames))?;
        let n = frames.len();
        let count = self.sim.lidar().count;
        let mut index = Array1::<i64>::zeros(n);
        let mut stamp = Array1::<f64>::zeros(n);
        let mut ranges = Array2::<f32>::zeros((n, count));
        let mut odom = Array2::<f64>::zeros((n, 3));
        let mut truth = Array2::<f64>::zeros((n, 3));
        let mut command = Array2::<f64>::zeros((n, 2));
        for (i, f) in frames.iter().enumerate() {
            let s = &f.state;
            index[i] = s.index as i64;
            stamp[i] = s.stamp;
            for (k, r) in f.ranges.iter().enumerate() {
                ranges[(i, k)] = *r;
            }
            for (j, v) in s.odom.to_array().into_iter().enumerate() {
                odom[(i, j)] = v;
            }
            for (j, v) in s.truth.to_array().into_iter().enumerate() {
                truth[(i, j)] = v;
            }
            command[(i, 0)] = s.command.0;
            command[(i, 1)] = s.command.1;
        }
        Ok((
            index.into_pyarray(py),
            stamp.into_pyarray(py),
            ranges.into_pyarray(py),
            odom.into_pyarray(py),
            truth.into_pyarray(py),
            command.into_pyarray(py),
        ))
    }

    /// Whether the current run has produced its last frame (True before any `start`).
    #[getter]
    fn finished(&self) -> bool {
        self.run.as_ref().is_none_or(|r| r.is_finished())
    }

    /// Whether every waypoint of the current run was reached or skipped.
    #[getter]
    fn route_done(&self) -> bool {
        self.run.as_ref().is_some_and(|r| r.route_done())
    }

    /// Indices of the waypoints the current run gave up on (no progress for stall_timeout s).
    #[getter]
    fn skipped_waypoints(&self) -> Vec<usize> {
        self.run
            .as_ref()
            .map(|r| r.follower().skipped().to_vec())
            .unwrap_or_default()
    }

    /// One scan from the robot pose (x m, y m, theta rad) with the noise of frame `index`.
    #[pyo3(signature = (pose, index=0))]
    fn scan_at<'py>(
        &self,
        py: Python<'py>,
        pose: (f64, f64, f64),
        index: u64,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let (x, y, theta) = pose;
        if !(x.is_finite() && y.is_finite() && theta.is_finite()) {
            return Err(PyValueError::new_err(
                "pose must be finite (x m, y m, theta rad)",
            ));
        }
        let state = sim2d::FrameState {
            index,
            stamp: 0.0,
            odom: Pose2::new(x, y, theta),
            truth: Pose2::new(x, y, theta),
            command: (0.0, 0.0),
        };
        let sim = &self.sim;
        let ranges = detached(py, || sim.scan(&state))?;
        Ok(Array1::from(ranges).into_pyarray(py))
    }

    /// The rasterised true occupancy grid: (data int8 (height, width), row 0 at the lowest y,
    /// resolution m, origin_x m, origin_y m).
    #[pyo3(signature = (resolution=0.05, margin=0.5))]
    fn true_grid<'py>(
        &self,
        py: Python<'py>,
        resolution: f64,
        margin: f64,
    ) -> PyResult<(Bound<'py, PyArray2<i8>>, f64, f64, f64)> {
        let world = self.sim.world().clone();
        let grid =
            detached(py, || TrueGrid::rasterize(&world, resolution, margin))?.map_err(sim_err)?;
        let data = Array2::from_shape_vec((grid.height, grid.width), grid.data)
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        Ok((
            data.into_pyarray(py),
            grid.resolution,
            grid.origin[0],
            grid.origin[1],
        ))
    }

    /// Distance (m) from each point of an (n, 2) array to the nearest surface.
    fn distance_to_surface<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let pts = points_of(&points)?;
        let world = self.sim.world().clone();
        let d = detached(py, || world.distances_to_surface(&pts))?;
        Ok(Array1::from(d).into_pyarray(py))
    }

    /// Whether each point of an (n, 2) array lies inside a solid obstacle.
    fn inside_obstacle<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<bool>>> {
        let pts = points_of(&points)?;
        let world = self.sim.world().clone();
        let inside: Vec<bool> = detached(py, || {
            pts.iter().map(|p| world.is_inside_solid(*p)).collect()
        })?;
        Ok(Array1::from(inside).into_pyarray(py))
    }
}

/// Adds the simulator classes to `_core`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimulator>()?;
    Ok(())
}
