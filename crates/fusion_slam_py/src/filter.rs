//! `_core.Filter`: the particle filter behind `fusion_slam.FusionSlam`.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyInt};

use fusion_slam::config::{self, ConfigValue, FieldKind, SlamConfig};
use fusion_slam::diagnostics::{DiagnosticValue, StepDiagnostics};
use fusion_slam::filter::{SlamFilter, MAX_MAP_CELLS};
use fusion_slam::laser::{LaserGeometry, MAX_BEAMS, MAX_OFFSET_M};
use fusion_slam::pose::Pose2;
use fusion_slam::trajectory::Between;
use fusion_slam::SlamError;

use crate::error::{guarded, slam_err};
use crate::shared::Shared;

/// `value` as a `T`; `name` (e.g. "config seed") and `what` ("an int") say in the error what
/// was expected.
pub(crate) fn get<'py, T: FromPyObjectOwned<'py>>(
    value: &Bound<'py, PyAny>,
    name: &str,
    what: &str,
) -> PyResult<T> {
    value.extract::<T>().map_err(|_| {
        let repr = value.repr().map(|r| r.to_string()).unwrap_or_default();
        if value.is_instance_of::<PyInt>() && !value.is_instance_of::<PyBool>() {
            // An int of the right kind that does not fit: say so, not "must be an int".
            PyValueError::new_err(format!("{name} must be {what}; {repr} is out of range"))
        } else {
            PyTypeError::new_err(format!("{name} must be {what}, got {repr}"))
        }
    })
}

/// Builds the core configuration from a dict of `SlamConfig` field names: each value is
/// converted to its field's kind, then set and checked by the core.
fn config_from_dict(d: &Bound<'_, PyDict>) -> PyResult<SlamConfig> {
    let mut c = SlamConfig::default();
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let field = config::field(&key).map_err(slam_err)?;
        let name = format!("config {key}");
        let value = match field.kind() {
            FieldKind::Bool => ConfigValue::Bool(get(&v, &name, "a bool")?),
            FieldKind::Int => ConfigValue::Int(get(&v, &name, "an int")?),
            FieldKind::Float => ConfigValue::Float(get(&v, &name, "a number")?),
            FieldKind::Choice => ConfigValue::Str(get(&v, &name, "a string")?),
        };
        field.set(&mut c, value).map_err(slam_err)?;
    }
    c.validate().map_err(slam_err)?;
    Ok(c)
}

/// A core value as a Python object.
pub(crate) fn py_value<'py>(py: Python<'py>, value: ConfigValue) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        ConfigValue::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        ConfigValue::Int(i) => i.into_pyobject(py)?.into_any(),
        ConfigValue::Float(f) => f.into_pyobject(py)?.into_any(),
        ConfigValue::Str(s) => s.into_pyobject(py)?.into_any(),
    })
}

/// `_core.validate_config(config)`: raises what `Filter(config, ...)` would for the config.
#[pyfunction]
pub fn validate_config(config: &Bound<'_, PyDict>) -> PyResult<()> {
    config_from_dict(config).map(|_| ())
}

/// `_core.CONFIG_DEFAULTS`: every config field's default, in the core's order.
pub fn config_defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for f in config::FIELDS {
        out.set_item(f.name, py_value(py, f.default_value())?)?;
    }
    Ok(out)
}

/// `_core.LIMITS`: the config fields' upper bounds, and a laser's most beams.
pub fn limits<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for f in config::FIELDS {
        if let Some(most) = f.bounds.most() {
            out.set_item(f.name, py_value(py, most)?)?;
        }
    }
    out.set_item("beams", MAX_BEAMS)?;
    out.set_item("map_cells", MAX_MAP_CELLS)?;
    out.set_item("laser_offset", MAX_OFFSET_M)?;
    Ok(out)
}

/// `_core.validate_laser(...)`: raises what `Filter` would for this laser (angles rad,
/// ranges m, offset (x m, y m, yaw rad)).
#[pyfunction]
pub fn validate_laser(
    angle_min: f64,
    angle_increment: f64,
    count: &Bound<'_, PyAny>,
    range_min: f64,
    range_max: f64,
    offset: (f64, f64, f64),
) -> PyResult<()> {
    let count: i128 = get(count, "laser count", "an int")?;
    let (x, y, yaw) = offset;
    let offset = Pose2 { x, y, theta: yaw };
    LaserGeometry::check(
        angle_min,
        angle_increment,
        count,
        range_min,
        range_max,
        offset,
    )
    .map_err(slam_err)
}

/// The keys of `Filter.diagnostics()`, in order: the core's [`StepDiagnostics::FIELD_NAMES`],
/// then `best_particle`.
pub fn diagnostics_fields() -> Vec<&'static str> {
    let mut names = StepDiagnostics::FIELD_NAMES.to_vec();
    names.push("best_particle");
    names
}

/// The laser tuple of `Filter(...)` and `step`: angle_min rad, angle_increment rad, count,
/// range_min m, range_max m, offset x m, y m, yaw rad.
pub(crate) type LaserTuple = (f64, f64, usize, f64, f64, f64, f64, f64);

/// The geometry a [`LaserTuple`] describes, checked.
pub(crate) fn laser_geometry(laser: LaserTuple) -> Result<LaserGeometry, SlamError> {
    let (amin, ainc, count, rmin, rmax, ox, oy, ot) = laser;
    LaserGeometry::new(amin, ainc, count, rmin, rmax, Pose2::new(ox, oy, ot))
}

/// An odometry pose as given, its angle wrapped when it is finite (a non-finite one is left
/// for the filter to refuse with its own message).
fn odometry_pose(odom: (f64, f64, f64)) -> Pose2 {
    let raw = Pose2 {
        x: odom.0,
        y: odom.1,
        theta: odom.2,
    };
    if raw.is_finite() {
        Pose2::new(raw.x, raw.y, raw.theta)
    } else {
        raw
    }
}

pub(crate) fn pose_tuple(p: Pose2) -> (f64, f64, f64) {
    (p.x, p.y, p.theta)
}

/// `map()`'s result: ROS values, probabilities, resolution m, origin x m, origin y m.
type MapArrays<'py> = (
    Bound<'py, PyArray2<i8>>,
    Bound<'py, PyArray2<f32>>,
    f64,
    f64,
    f64,
);

/// `particles()`'s result: poses (n, 3) and normalised weights (n,).
pub(crate) type ParticleArrays<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray1<f64>>);

/// The particle filter (see `fusion_slam.FusionSlam`, which wraps it).
///
/// The filter is [`Shared`] between threads: reads wait for a step, never raise.
#[pyclass(name = "Filter", module = "fusion_slam._core", frozen)]
pub struct PyFilter {
    inner: Shared<SlamFilter>,
}

impl PyFilter {
    fn of(filter: SlamFilter) -> Self {
        Self {
            inner: Shared::new(filter),
        }
    }

    fn with<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut SlamFilter) -> PyResult<T> + Send,
    ) -> PyResult<T> {
        self.inner.with(py, f)
    }
}

#[pymethods]
impl PyFilter {
    /// An independent copy in the current state (`copy.copy` and `copy.deepcopy`).
    fn __copy__(&self, py: Python<'_>) -> PyResult<Self> {
        self.with(py, |f| f.try_clone().map(Self::of).map_err(slam_err))
    }

    fn __deepcopy__(&self, py: Python<'_>, memo: &Bound<'_, PyAny>) -> PyResult<Self> {
        let _ = memo; // nothing inside refers to Python objects
        self.__copy__(py)
    }

    /// The filter's state as a state file's bytes (the filter is not changed).
    fn save_state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = self.with(py, |f| Ok(f.save_state()))?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// The filter a state file's bytes hold; `threads` replaces the saved thread count.
    #[staticmethod]
    #[pyo3(signature = (data, threads=None))]
    fn load_state(py: Python<'_>, data: &[u8], threads: Option<usize>) -> PyResult<Self> {
        py.detach(|| guarded(|| SlamFilter::load_state(data, threads).map_err(slam_err)))
            .map(Self::of)
    }

    /// The configuration as a dict of SlamConfig fields.
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let values = self.with(py, |f| {
            Ok(config::FIELDS
                .iter()
                .map(|field| (field.name, field.value_in(f.config())))
                .collect::<Vec<_>>())
        })?;
        let out = PyDict::new(py);
        for (name, value) in values {
            out.set_item(name, py_value(py, value)?)?;
        }
        Ok(out)
    }

    /// The laser as last given: the tuple of `new`.
    fn laser(&self, py: Python<'_>) -> PyResult<LaserTuple> {
        self.with(py, |f| {
            let l = f.given_laser();
            let o = l.offset;
            Ok((
                l.angle_min,
                l.angle_increment,
                l.count(),
                l.range_min,
                l.range_max,
                o.x,
                o.y,
                o.theta,
            ))
        })
    }

    /// (stamp s, (x m, y m, theta rad)) of the last accepted step's odometry as given, `None`
    /// before the first step.
    #[allow(clippy::type_complexity)]
    fn last_reading(&self, py: Python<'_>) -> PyResult<Option<(f64, (f64, f64, f64))>> {
        self.with(py, |f| {
            Ok(f.last_reading().map(|(t, p)| (t, pose_tuple(p))))
        })
    }

    /// The map-frame pose of the first step, if the filter was made with one.
    fn initial_pose(&self, py: Python<'_>) -> PyResult<Option<(f64, f64, f64)>> {
        self.with(py, |f| Ok(f.initial_pose().map(pose_tuple)))
    }

    /// config: dict of SlamConfig fields; laser: (angle_min rad, angle_increment rad, count,
    /// range_min m, range_max m, offset_x m, offset_y m, offset_yaw rad); initial_pose: map-frame
    /// pose of the first step, or None for the odometry frame.
    #[new]
    #[pyo3(signature = (config, laser, initial_pose=None))]
    fn new(
        config: &Bound<'_, PyDict>,
        laser: LaserTuple,
        initial_pose: Option<(f64, f64, f64)>,
    ) -> PyResult<Self> {
        let config = config_from_dict(config)?;
        guarded(|| {
            let geometry = laser_geometry(laser).map_err(slam_err)?;
            let initial = initial_pose.map(|(x, y, t)| Pose2::new(x, y, t));
            let inner = SlamFilter::new(config, geometry, initial).map_err(slam_err)?;
            Ok(Self::of(inner))
        })
    }

    /// Processes one scan (float64 ranges, metres) at odometry pose `odom` and time `stamp`
    /// (seconds); returns the best pose (x m, y m, theta rad). The GIL is released. `laser`
    /// (the tuple of `new`) is this scan's geometry when it differs from the filter's; it
    /// becomes the filter's for the steps after it, and a refused step keeps the old one.
    #[pyo3(signature = (ranges, odom, stamp, laser=None))]
    fn step(
        &self,
        py: Python<'_>,
        ranges: PyReadonlyArray1<'_, f64>,
        odom: (f64, f64, f64),
        stamp: f64,
        laser: Option<LaserTuple>,
    ) -> PyResult<(f64, f64, f64)> {
        let ranges: Vec<f64> = ranges.as_array().iter().copied().collect();
        let odom = odometry_pose(odom);
        self.with(py, |inner| match laser {
            None => inner.step(&ranges, odom, stamp).map_err(slam_err),
            Some(laser) => {
                let geometry = laser_geometry(laser).map_err(slam_err)?;
                inner
                    .step_with_laser(&geometry, &ranges, odom, stamp)
                    .map_err(slam_err)
            }
        })
        .map(pose_tuple)
    }

    /// Checks a step's input without changing anything (raises ValueError): the beam count,
    /// finite odometry and stamp, non-decreasing stamps, and a map that stays within bounds.
    fn validate_step(
        &self,
        py: Python<'_>,
        ranges: PyReadonlyArray1<'_, f64>,
        odom: (f64, f64, f64),
        stamp: f64,
    ) -> PyResult<()> {
        let ranges: Vec<f64> = ranges.as_array().iter().copied().collect();
        let o = Pose2 {
            x: odom.0,
            y: odom.1,
            theta: odom.2,
        };
        self.with(py, |f| {
            f.validate_step(&ranges, &o, stamp).map_err(slam_err)
        })
    }

    /// (n, 4) array: stamp s, x m, y m, theta rad of the best particle (or `particle`) for
    /// every step; `between` is "smoothed", "interpolated" or "forward".
    #[pyo3(signature = (particle, between="smoothed"))]
    fn trajectory<'py>(
        &self,
        py: Python<'py>,
        particle: Option<usize>,
        between: &str,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let between = match between {
            "smoothed" => Between::Smoothed,
            "interpolated" => Between::Interpolated,
            "forward" => Between::Forward,
            other => {
                return Err(PyValueError::new_err(format!(
                    "between must be \"smoothed\", \"interpolated\" or \"forward\", got {other:?}"
                )))
            }
        };
        let arr = self.with(py, |f| {
            let i = match particle {
                None => f.best_index(),
                Some(i) if i < f.particles().len() => i,
                Some(i) => {
                    return Err(PyValueError::new_err(format!(
                        "particle index {i} out of range"
                    )))
                }
            };
            let traj = f.trajectory_of(i, between);
            let mut flat = Vec::with_capacity(traj.len() * 4);
            for (s, p) in &traj {
                flat.extend_from_slice(&[*s, p.x, p.y, p.theta]);
            }
            Ok(Array2::from_shape_vec((traj.len(), 4), flat).expect("shape"))
        })?;
        Ok(arr.into_pyarray(py))
    }

    /// Best particle's map: (ros int8 (h, w), probabilities float32 (h, w), resolution m,
    /// origin_x m, origin_y m), row 0 at the lowest y. Empty arrays before the first scan.
    fn map<'py>(&self, py: Python<'py>) -> PyResult<MapArrays<'py>> {
        let (ros, prob, res, x0, y0) = self.with(py, |f| {
            let rect = f.best_map_rect().map_err(slam_err)?;
            let grid = f.best_grid();
            let res = grid.resolution();
            let thr = f.config().occupancy_threshold();
            Ok(match rect {
                None => (Array2::zeros((0, 0)), Array2::zeros((0, 0)), res, 0.0, 0.0),
                Some(rect) => {
                    let shape = (rect.height(), rect.width());
                    let ros = Array2::from_shape_vec(shape, grid.ros_values(rect, thr));
                    let prob = Array2::from_shape_vec(shape, grid.probabilities(rect));
                    (
                        ros.expect("shape"),
                        prob.expect("shape"),
                        res,
                        rect.min_x as f64 * res,
                        rect.min_y as f64 * res,
                    )
                }
            })
        })?;
        Ok((ros.into_pyarray(py), prob.into_pyarray(py), res, x0, y0))
    }

    /// (poses (n, 3) at the last step, normalised weights (n,)).
    fn particles<'py>(&self, py: Python<'py>) -> PyResult<ParticleArrays<'py>> {
        let (poses, weights) = self.with(py, |f| {
            let n = f.particles().len();
            let mut flat = Vec::with_capacity(n * 3);
            for i in 0..n {
                let p = f.particle_pose_now(i);
                flat.extend_from_slice(&[p.x, p.y, p.theta]);
            }
            let poses = Array2::from_shape_vec((n, 3), flat).expect("shape");
            Ok((poses, f.weights()))
        })?;
        Ok((poses.into_pyarray(py), PyArray1::from_vec(py, weights)))
    }

    /// Diagnostics of the last step as a dict.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let (fields, best) = self.with(py, |f| Ok((f.diagnostics().fields(), f.best_index())))?;
        let out = PyDict::new(py);
        for (name, value) in fields {
            match value {
                DiagnosticValue::Flag(b) => out.set_item(name, b)?,
                DiagnosticValue::Count(n) => out.set_item(name, n)?,
                DiagnosticValue::Real(x) => out.set_item(name, x)?,
            }
        }
        out.set_item("best_particle", best)?;
        Ok(out)
    }

    /// The best particle's pose now (x m, y m, theta rad), `None` before the first step.
    fn current_pose(&self, py: Python<'_>) -> PyResult<Option<(f64, f64, f64)>> {
        self.with(py, |f| {
            Ok((f.step_count() > 0).then(|| pose_tuple(f.particle_pose_now(f.best_index()))))
        })
    }

    /// The accepted loop closures: (from_step, to_step, from_stamp s, to_stamp s,
    /// (x m, y m, theta rad) of the newer pose seen from the older, score).
    #[allow(clippy::type_complexity)]
    fn loop_closures(
        &self,
        py: Python<'_>,
    ) -> PyResult<Vec<(usize, usize, f64, f64, (f64, f64, f64), f64)>> {
        self.with(py, |f| {
            Ok(f.loop_closures()
                .iter()
                .map(|c| {
                    (
                        c.from_step,
                        c.to_step,
                        c.from_stamp,
                        c.to_stamp,
                        pose_tuple(c.relative),
                        c.score,
                    )
                })
                .collect())
        })
    }

    /// Loop-closure candidates rejected so far.
    fn loop_rejections(&self, py: Python<'_>) -> PyResult<usize> {
        self.with(py, |f| Ok(f.loop_rejections()))
    }

    /// Bytes of map memory over all particles, shared tiles counted once.
    fn map_memory_bytes(&self, py: Python<'_>) -> PyResult<usize> {
        self.with(py, |f| Ok(f.map_memory_bytes()))
    }

    #[getter]
    fn step_count(&self, py: Python<'_>) -> PyResult<usize> {
        self.with(py, |f| Ok(f.step_count()))
    }

    #[getter]
    fn processed_count(&self, py: Python<'_>) -> PyResult<u64> {
        self.with(py, |f| Ok(f.processed_count()))
    }
}
