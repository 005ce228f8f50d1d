//! Bindings of the section 4 controllers and the closed-loop simulation.

use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::real_vec;
use super::errors::{DimensionError, InvalidValueError};
use super::robot::PyTwoLinkArm;
use crate::robot::control::{self, DobTracking, Friction, Passivity, Sinusoid, Tracking};

/// `(q_d, qd_d, qdd_d)` as numpy arrays.
type Desired<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

fn pair(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<[f64; 2]> {
    let v = real_vec(obj, what)?;
    match v.len() {
        1 => Ok([v[0], v[0]]),
        2 => Ok([v[0], v[1]]),
        n => Err(DimensionError::new_err(format!(
            "{what}: expected 1 or 2 values (one per joint), got {n}"
        ))),
    }
}

/// Desired joint trajectory ``q_d(t) = c + a sin(w t + phi)`` per joint.
#[pyclass(frozen, module = "dobkit._core", name = "Sinusoid")]
#[derive(Clone)]
pub struct PySinusoid {
    pub(crate) inner: Sinusoid,
}

#[pymethods]
impl PySinusoid {
    #[new]
    #[pyo3(signature = (c, a, w, phi = None))]
    fn new(
        c: &Bound<'_, PyAny>,
        a: &Bound<'_, PyAny>,
        w: &Bound<'_, PyAny>,
        phi: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let phi = match phi {
            Some(p) => pair(p, "phi")?,
            None => [0.0; 2],
        };
        Ok(Self {
            inner: Sinusoid {
                c: pair(c, "c")?,
                a: pair(a, "a")?,
                w: pair(w, "w")?,
                phi,
            },
        })
    }

    /// ``(q_d, qd_d, qdd_d)`` at time ``t``.
    fn __call__<'py>(&self, py: Python<'py>, t: f64) -> Desired<'py> {
        let (q, qd, qdd) = self.inner.eval(t);
        (
            PyArray1::from_slice(py, &q),
            PyArray1::from_slice(py, &qd),
            PyArray1::from_slice(py, &qdd),
        )
    }
}

/// The DOB-based robot tracking controller of sections 4.1-4.3.
///
/// Parameters
/// ----------
/// mbar : pair of float
///     Diagonal ``Mbar`` (eq. 64), the constant part of the inertia.
/// tau : pair of float
///     Time constants of the per-joint ``Q = 1/(tau s + 1)`` (eq. 67).
/// zeta, lam : pair of float
///     Damping ``Z`` and bandwidth ``Lambda`` of the tracking law (eq. 71).
/// trajectory : Sinusoid
/// model : TwoLinkArm, optional
///     Estimated model for the feedforward of eq. (66); ``None`` (default) is the Remark of
///     section 4.4 (all nonlinear terms left to the DOB).
/// dt : float
///     Sampling time: the DOB filter is stepped by exact zero-order hold.
///
/// Notes
/// -----
/// ``reset(q0, qd0)`` then ``step(t, q, qd) -> tau`` once per sample.
#[pyclass(module = "dobkit._core", name = "DobTrackingController")]
#[derive(Clone)]
pub struct PyDob {
    inner: DobTracking,
    traj: Sinusoid,
}

#[pymethods]
impl PyDob {
    #[new]
    #[pyo3(signature = (mbar, tau, zeta, lam, trajectory, *, model = None, dt))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        mbar: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
        zeta: &Bound<'_, PyAny>,
        lam: &Bound<'_, PyAny>,
        trajectory: &PySinusoid,
        model: Option<&PyTwoLinkArm>,
        dt: f64,
    ) -> PyResult<Self> {
        let gains = Tracking {
            zeta: pair(zeta, "zeta")?,
            lam: pair(lam, "lam")?,
        };
        Ok(Self {
            inner: DobTracking::new(
                pair(mbar, "mbar")?,
                pair(tau, "tau")?,
                gains,
                model.map(|m| m.inner),
                dt,
            )?,
            traj: trajectory.inner,
        })
    }

    /// Starts a run: ``qd_r = qd0`` and no disturbance estimate.
    #[pyo3(signature = (q0, qd0))]
    fn reset(&mut self, q0: &Bound<'_, PyAny>, qd0: &Bound<'_, PyAny>) -> PyResult<()> {
        pair(q0, "q0")?;
        self.inner.reset(pair(qd0, "qd0")?);
        Ok(())
    }

    /// The torque for the sample at ``t`` (then the state advances by ``dt``).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = self
            .inner
            .step(pair(q, "q")?, pair(qd, "qd")?, self.traj.eval(t));
        Ok(PyArray1::from_slice(py, &u))
    }

    /// ``K_v = Mbar / tau`` of the equivalent passivity controller (eq. 69).
    #[getter]
    #[allow(non_snake_case)]
    fn Kv(&self) -> (f64, f64) {
        (
            self.inner.mbar[0] / self.inner.tau[0],
            self.inner.mbar[1] / self.inner.tau[1],
        )
    }
}

/// The passivity-based controller of eq. (70); build it with :func:`equivalent_passivity`.
#[pyclass(module = "dobkit._core", name = "PassivityController")]
#[derive(Clone)]
pub struct PyPassivity {
    inner: Passivity,
    traj: Sinusoid,
}

#[pymethods]
impl PyPassivity {
    /// The torque for the sample at ``t`` (then ``qd_r`` advances by the matching step).
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let u = self
            .inner
            .step(pair(q, "q")?, pair(qd, "qd")?, self.traj.eval(t));
        Ok(PyArray1::from_slice(py, &u))
    }

    /// ``K_v`` (eq. 70).
    #[getter]
    #[allow(non_snake_case)]
    fn Kv(&self) -> (f64, f64) {
        (self.inner.kv[0], self.inner.kv[1])
    }
}

/// The passivity controller equal to ``dob`` (section 4.4): ``K_v = Mbar/tau`` (eq. 69), the
/// integrator step matching the DOB's exact ZOH filter, and the initial ``qd_r`` that makes
/// the two produce the same torques from the current state on.
#[pyfunction]
pub(crate) fn equivalent_passivity(dob: &PyDob) -> PyPassivity {
    PyPassivity {
        inner: control::equivalent_passivity(&dob.inner),
        traj: dob.traj,
    }
}

/// Closed-loop run of the two-link arm in Rust: RK4 with the torque held over each step.
///
/// Parameters
/// ----------
/// robot : TwoLinkArm
///     The true robot.
/// controller : DobTrackingController
///     Copied and reset at ``(q0, qd0)`` (the trajectory's start by default).
/// t_final, dt : float
/// coulomb, viscous : pair of float, optional
///     Friction torques ``coulomb sign(qd) + viscous qd`` opposing the motion.
///
/// Returns
/// -------
/// dict
///     ``t`` (N,), ``q``, ``qd``, ``tau`` (2, N), ``e = q - q_d`` (2, N).
#[pyfunction]
#[pyo3(signature = (robot, controller, *, t_final, dt, q0 = None, qd0 = None, coulomb = None, viscous = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    robot: &PyTwoLinkArm,
    controller: &PyDob,
    t_final: f64,
    dt: f64,
    q0: Option<&Bound<'py, PyAny>>,
    qd0: Option<&Bound<'py, PyAny>>,
    coulomb: Option<&Bound<'py, PyAny>>,
    viscous: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    if (dt - controller.inner.dt).abs() > 1e-12 * dt.abs() || !dt.is_finite() {
        return Err(InvalidValueError::new_err(format!(
            "the controller samples at dt = {}, the simulation at dt = {dt}",
            controller.inner.dt
        )));
    }
    let start = match (q0, qd0) {
        (None, None) => None,
        (q0, qd0) => {
            let (q_s, qd_s, _) = controller.traj.eval(0.0);
            Some((
                q0.map(|v| pair(v, "q0")).transpose()?.unwrap_or(q_s),
                qd0.map(|v| pair(v, "qd0")).transpose()?.unwrap_or(qd_s),
            ))
        }
    };
    let friction = Friction {
        coulomb: coulomb
            .map(|v| pair(v, "coulomb"))
            .transpose()?
            .unwrap_or([0.0; 2]),
        viscous: viscous
            .map(|v| pair(v, "viscous"))
            .transpose()?
            .unwrap_or([0.0; 2]),
    };
    let (arm, ctl, traj) = (robot.inner, &controller.inner, &controller.traj);
    let run = py.detach(|| control::run_tracking(&arm, ctl, traj, start, t_final, friction))?;
    // (samples, 2) -> (2, samples), the python-control (signal, time) layout
    let rows = |v: &[[f64; 2]]| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let r: Vec<Vec<f64>> = (0..2).map(|i| v.iter().map(|x| x[i]).collect()).collect();
        PyArray2::from_vec2(py, &r).map_err(|err| InvalidValueError::new_err(err.to_string()))
    };
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, run.t.clone()))?;
    d.set_item("q", rows(&run.q)?)?;
    d.set_item("qd", rows(&run.qd)?)?;
    d.set_item("tau", rows(&run.tau)?)?;
    d.set_item("e", rows(&run.e)?)?;
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySinusoid>()?;
    m.add_class::<PyDob>()?;
    m.add_class::<PyPassivity>()?;
    m.add_function(wrap_pyfunction!(equivalent_passivity, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    Ok(())
}
