//! `_core.Localizer`: Monte Carlo localization on a frozen map (see
//! `fusion_slam.Localizer`, which wraps it).

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyInt};

use fusion_slam::config::ConfigValue;
use fusion_slam::localization::{DistanceField, Localizer, LocalizerParams};
use fusion_slam::pose::Pose2;

use crate::error::{guarded, slam_err};
use crate::filter::{get, laser_geometry, pose_tuple, py_value, LaserTuple, ParticleArrays};
use crate::shared::Shared;

/// The localizer, [`Shared`] between threads as `_core.Filter` is.
#[pyclass(name = "Localizer", module = "fusion_slam._core", frozen)]
pub struct PyLocalizer {
    inner: Shared<Localizer>,
}

/// `_core.LOCALIZER_DEFAULTS`: every localizer setting's default, in order.
pub fn localizer_defaults<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (name, value) in LocalizerParams::default().values() {
        out.set_item(name, py_value(py, value)?)?;
    }
    Ok(out)
}

fn params_from_dict(d: &Bound<'_, PyDict>) -> PyResult<LocalizerParams> {
    let mut p = LocalizerParams::default();
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let name = format!("localizer {key}");
        let value = if v.is_instance_of::<PyInt>() && !v.is_instance_of::<PyBool>() {
            ConfigValue::Int(get(&v, &name, "an int")?)
        } else {
            ConfigValue::Float(get(&v, &name, "a number")?)
        };
        p.set(&key, value).map_err(slam_err)?;
    }
    p.validate().map_err(slam_err)?;
    Ok(p)
}

impl PyLocalizer {
    fn with<T: Send>(
        &self,
        py: Python<'_>,
        f: impl FnOnce(&mut Localizer) -> PyResult<T> + Send,
    ) -> PyResult<T> {
        self.inner.with(py, f)
    }
}

#[pymethods]
impl PyLocalizer {
    /// map: ROS values (h, w), row 0 at the lowest y; resolution m; origin (x m, y m) of cell
    /// (0, 0)'s corner; laser: the tuple of `Filter`; params: LocalizerConfig fields;
    /// initial_pose: None for global localization.
    #[new]
    #[pyo3(signature = (map, resolution, origin, laser, params, initial_pose=None))]
    fn new(
        py: Python<'_>,
        map: PyReadonlyArray2<'_, i8>,
        resolution: f64,
        origin: (f64, f64),
        laser: LaserTuple,
        params: &Bound<'_, PyDict>,
        initial_pose: Option<(f64, f64, f64)>,
    ) -> PyResult<Self> {
        let params = params_from_dict(params)?;
        let view = map.as_array();
        let (h, w) = view.dim();
        let values: Vec<i8> = view.iter().copied().collect();
        let cap = params.unmatched_distance * 2.0;
        py.detach(|| {
            guarded(|| {
                let field =
                    DistanceField::new(&values, w, h, resolution, origin, cap).map_err(slam_err)?;
                let laser = laser_geometry(laser).map_err(slam_err)?;
                let initial = initial_pose.map(|(x, y, t)| Pose2::new(x, y, t));
                Localizer::new(params, field, laser, initial).map_err(slam_err)
            })
        })
        .map(|inner| Self {
            inner: Shared::new(inner),
        })
    }

    /// One scan (float64 ranges, metres) at odometry `odom` and `stamp` (seconds); returns the
    /// estimate (x m, y m, theta rad). The GIL is released.
    fn step(
        &self,
        py: Python<'_>,
        ranges: PyReadonlyArray1<'_, f64>,
        odom: (f64, f64, f64),
        stamp: f64,
    ) -> PyResult<(f64, f64, f64)> {
        let ranges: Vec<f64> = ranges.as_array().iter().copied().collect();
        let odom = Pose2 {
            x: odom.0,
            y: odom.1,
            theta: odom.2,
        };
        self.with(py, |l| l.step(&ranges, odom, stamp).map_err(slam_err))
            .map(pose_tuple)
    }

    /// The estimate now, None before the first step.
    fn pose(&self, py: Python<'_>) -> PyResult<Option<(f64, f64, f64)>> {
        self.with(py, |l| Ok(l.pose().map(pose_tuple)))
    }

    /// (poses (n, 3), normalised weights (n,)).
    fn particles<'py>(&self, py: Python<'py>) -> PyResult<ParticleArrays<'py>> {
        let (poses, weights) = self.with(py, |l| {
            let (poses, weights) = l.particles();
            let flat: Vec<f64> = poses.iter().flat_map(|p| [p.x, p.y, p.theta]).collect();
            Ok((
                Array2::from_shape_vec((poses.len(), 3), flat).expect("shape"),
                weights,
            ))
        })?;
        Ok((poses.into_pyarray(py), PyArray1::from_vec(py, weights)))
    }

    /// (n, 4): stamp s, x m, y m, theta rad of the estimate at every step.
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let arr = self.with(py, |l| {
            let t = l.trajectory();
            let flat: Vec<f64> = t
                .iter()
                .flat_map(|(s, p)| [*s, p.x, p.y, p.theta])
                .collect();
            Ok(Array2::from_shape_vec((t.len(), 4), flat).expect("shape"))
        })?;
        Ok(arr.into_pyarray(py))
    }

    /// What the last step did, as a dict.
    fn diagnostics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = self.with(py, |l| Ok(*l.diagnostics()))?;
        let out = PyDict::new(py);
        out.set_item("updated", d.updated)?;
        out.set_item("particles", d.particles)?;
        out.set_item("n_eff", d.n_eff)?;
        out.set_item("position_spread_m", d.position_spread_m)?;
        out.set_item("heading_spread_rad", d.heading_spread_rad)?;
        out.set_item("injected", d.injected)?;
        out.set_item("beam_likelihood", d.beam_likelihood)?;
        out.set_item("w_slow", d.w_slow)?;
        out.set_item("w_fast", d.w_fast)?;
        Ok(out)
    }

    /// Spreads the particles over the free space again (global localization).
    fn start_global(&self, py: Python<'_>) -> PyResult<()> {
        self.with(py, |l| {
            l.start_global();
            Ok(())
        })
    }

    /// Puts the particles around `pose` (map frame).
    fn start_at(&self, py: Python<'_>, pose: (f64, f64, f64)) -> PyResult<()> {
        let p = Pose2::new(pose.0, pose.1, pose.2);
        if !p.is_finite() {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "pose must be finite",
            ));
        }
        self.with(py, |l| {
            l.start_at(p);
            Ok(())
        })
    }
}
