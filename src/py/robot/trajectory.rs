//! `dobkit.robots.Trajectory`: the desired motion `q_d(t)` of section 4.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use super::{decode, encode, per_joint};
use crate::py::convert::{real_array, real_vec};
use crate::py::errors::to_py;
use crate::py::errors::{DimensionError, InvalidValueError};
use crate::robot::Trajectory;

/// `(q_d, qd_d, qdd_d)` as numpy arrays.
type Desired<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// A desired joint trajectory: ``traj(t) -> (q_d, qd_d, qdd_d)``.
///
/// Build it with :meth:`sinusoid`, :meth:`quintic` or :meth:`sampled`.
///
/// Examples
/// --------
/// >>> from dobkit import robots
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
/// >>> q_d, qd_d, qdd_d = traj(0.0)
/// >>> qd_d  # a w
/// array([0.4, 0.3])
/// >>> move = robots.Trajectory.quintic(q0=[0.0], q1=[1.0], t0=0.0, t1=2.0)
/// >>> float(move(1.0)[0][0]), float(move(3.0)[0][0])  # half-way, then held
/// (0.5, 1.0)
#[pyclass(frozen, module = "dobkit._core", name = "Trajectory")]
#[derive(Clone)]
pub struct PyTrajectory {
    pub(crate) inner: Trajectory,
}

#[pymethods]
impl PyTrajectory {
    /// ``q_d(t) = c + a sin(w t + phi)`` per joint (scalars apply to every joint).
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    /// >>> q, qd, qdd = traj(np.pi / 4)
    /// >>> bool(np.allclose(q, [0.2 * np.sin(np.pi / 2), 0.1 * np.sin(3 * np.pi / 4)]))
    /// True
    #[staticmethod]
    #[pyo3(signature = (c, a, w, phi = None))]
    fn sinusoid(
        c: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        w: &Bound<'_, PyAny>,
        phi: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let n = [c, a, w]
            .iter()
            .map(|x| real_vec(x, "trajectory").map(|v| v.len()))
            .collect::<PyResult<Vec<_>>>()?
            .into_iter()
            .max()
            .unwrap_or(1);
        let phi = match phi {
            Some(p) => per_joint(p, n, "phi")?,
            None => vec![0.0; n],
        };
        Ok(Self {
            inner: Trajectory::sinusoid(
                per_joint(c, n, "c")?,
                per_joint(a, n, "a")?,
                per_joint(w, n, "w")?,
                phi,
            )
            .map_err(to_py)?,
        })
    }

    /// A rest-to-rest quintic move from ``q0`` at ``t0`` to ``q1`` at ``t1`` (zero velocity
    /// and acceleration at both ends), held outside ``[t0, t1]``.
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> move = robots.Trajectory.quintic(q0=[0.0], q1=[1.0], t0=0.0, t1=2.0)
    /// >>> [float(v[0]) for v in move(0.0)], float(move(1.0)[1][0])  # at rest, then 15/8 / T at mid
    /// ([0.0, 0.0, 0.0], 0.9375)
    #[staticmethod]
    fn quintic(q0: &Bound<'_, PyAny>, q1: &Bound<'_, PyAny>, t0: f64, t1: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Trajectory::quintic(real_vec(q0, "q0")?, real_vec(q1, "q1")?, t0, t1)
                .map_err(to_py)?,
        })
    }

    /// Samples ``q`` of shape ``(n_joints, N)`` at ``t0 + k dt``, linearly interpolated;
    /// ``qd`` and ``qdd`` by second-order differences unless given (same shape).
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> t = np.arange(0.0, 1.0, 1e-3)
    /// >>> traj = robots.Trajectory.sampled(np.vstack([np.sin(t), t**2]), dt=1e-3)
    /// >>> q, qd, qdd = traj(0.5)
    /// >>> bool(np.allclose(q, [np.sin(0.5), 0.25])), bool(np.allclose(qd, [np.cos(0.5), 1.0], atol=1e-6))
    /// (True, True)
    #[staticmethod]
    #[pyo3(signature = (q, dt, t0 = 0.0, qd = None, qdd = None))]
    fn sampled(
        q: &Bound<'_, PyAny>,
        dt: f64,
        t0: f64,
        qd: Option<&Bound<'_, PyAny>>,
        qdd: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let shape: Vec<usize> = q
            .getattr("shape")
            .and_then(|s| s.extract())
            .map_err(|_| DimensionError::new_err("q must be an (n_joints, N) array"))?;
        if shape.len() != 2 {
            return Err(DimensionError::new_err(format!(
                "q must be an (n_joints, N) array, got shape {shape:?}"
            )));
        }
        let (n, m) = (shape[0], shape[1]);
        let rows = |obj: &Bound<'_, PyAny>, what: &str| -> PyResult<Vec<Vec<f64>>> {
            let flat = real_array(obj, what, &[n, m])?;
            Ok((0..m)
                .map(|k| (0..n).map(|i| flat[i * m + k]).collect())
                .collect())
        };
        Ok(Self {
            inner: Trajectory::sampled(
                t0,
                dt,
                rows(q, "q")?,
                qd.map(|v| rows(v, "qd")).transpose()?,
                qdd.map(|v| rows(v, "qdd")).transpose()?,
            )
            .map_err(to_py)?,
        })
    }

    /// Number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.n_joints()
    }

    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let bytes = encode(&slf.get().inner)?;
        let ctor = py
            .import("dobkit._core")?
            .getattr("_trajectory_from_bytes")?;
        PyTuple::new(py, [ctor, (bytes,).into_pyobject(py)?.into_any()])
    }

    /// ``(q_d, qd_d, qdd_d)`` at time ``t``.
    fn __call__<'py>(&self, py: Python<'py>, t: f64) -> PyResult<Desired<'py>> {
        if !t.is_finite() {
            return Err(InvalidValueError::new_err(format!(
                "trajectory: t = {t} is not finite"
            )));
        }
        let (q, qd, qdd) = self.inner.eval(t);
        Ok((
            PyArray1::from_vec(py, q),
            PyArray1::from_vec(py, qd),
            PyArray1::from_vec(py, qdd),
        ))
    }
}

/// Rebuilds a pickled :class:`Trajectory`.
#[pyfunction]
fn _trajectory_from_bytes(bytes: &[u8]) -> PyResult<PyTrajectory> {
    let inner: Trajectory = decode(bytes, "trajectory")?;
    Ok(PyTrajectory {
        inner: inner.revalidated().map_err(to_py)?,
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrajectory>()?;
    m.add_function(wrap_pyfunction!(_trajectory_from_bytes, m)?)?;
    Ok(())
}
