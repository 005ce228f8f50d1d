//! Bindings of the section 4 trajectories, controllers and the closed-loop simulation.

use numpy::{PyArray1, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::convert::{real_array, real_vec, signal_mask};
use super::errors::{DimensionError, InvalidValueError, NumericalError};
use super::interrupt::interruptible;
use super::robot::{PySerialChain, PyTwoLinkArm};
use crate::robot::control::{
    self, ComputedTorque, Controller, DobTracking, Passivity, Pd, Tracking,
};
use crate::robot::run::{self, Disturbance, Integrator, RunSpec, TrackingRun};
use crate::robot::{Robot, Trajectory};

/// `(q_d, qd_d, qdd_d)` as numpy arrays.
type Desired<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// A per-joint parameter: `n` values, or one value for every joint.
fn per_joint(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let v = real_vec(obj, what)?;
    match v.len() {
        1 => Ok(vec![v[0]; n]),
        m if m == n => Ok(v),
        m => Err(DimensionError::new_err(format!(
            "{what}: expected 1 or {n} values (one per joint), got {m}"
        ))),
    }
}

/// A dobkit robot (TwoLinkArm or SerialChain) as the core's [`Robot`].
pub(crate) fn robot(obj: &Bound<'_, PyAny>) -> PyResult<Robot> {
    if let Ok(a) = obj.cast::<PyTwoLinkArm>() {
        return Ok(Robot::TwoLink(a.get().inner));
    }
    if let Ok(c) = obj.cast::<PySerialChain>() {
        return Ok(Robot::Chain(c.get().inner.clone()));
    }
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "expected a TwoLinkArm or a SerialChain, got {}",
        obj.get_type().name()?
    )))
}

/// A desired joint trajectory: ``traj(t) -> (q_d, qd_d, qdd_d)``.
///
/// Build it with :meth:`sinusoid`, :meth:`quintic` or :meth:`sampled`.
#[pyclass(frozen, module = "dobkit._core", name = "Trajectory")]
#[derive(Clone)]
pub struct PyTrajectory {
    pub(crate) inner: Trajectory,
}

#[pymethods]
impl PyTrajectory {
    /// ``q_d(t) = c + a sin(w t + phi)`` per joint (scalars apply to every joint).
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
            )?,
        })
    }

    /// A rest-to-rest quintic move from ``q0`` at ``t0`` to ``q1`` at ``t1`` (zero velocity
    /// and acceleration at both ends), held outside ``[t0, t1]``.
    #[staticmethod]
    fn quintic(q0: &Bound<'_, PyAny>, q1: &Bound<'_, PyAny>, t0: f64, t1: f64) -> PyResult<Self> {
        Ok(Self {
            inner: Trajectory::quintic(real_vec(q0, "q0")?, real_vec(q1, "q1")?, t0, t1)?,
        })
    }

    /// Samples ``q`` of shape ``(n_joints, N)`` at ``t0 + k dt``, linearly interpolated;
    /// ``qd`` and ``qdd`` by second-order differences unless given (same shape).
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
            )?,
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

/// The interface shared by the tracking controllers: ``reset(q0, qd0)``, then
/// ``step(t, q, qd) -> tau`` once per sample, the desired trajectory evaluated at ``t``.
#[pyclass(subclass, module = "dobkit._core", name = "TrackingController")]
#[derive(Clone)]
pub struct PyController {
    pub(crate) inner: Controller,
    pub(crate) traj: Trajectory,
}

impl PyController {
    fn joints(&self, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
        let v = real_vec(obj, what)?;
        if v.len() != self.inner.n_joints() {
            return Err(DimensionError::new_err(format!(
                "{what} has {} entries, the controller has {} joints",
                v.len(),
                self.inner.n_joints()
            )));
        }
        Ok(v)
    }

    fn with(inner: Controller, traj: &PyTrajectory) -> PyResult<Self> {
        if traj.inner.n_joints() != inner.n_joints() {
            return Err(DimensionError::new_err(format!(
                "the trajectory has {} joints, the controller {}",
                traj.inner.n_joints(),
                inner.n_joints()
            )));
        }
        Ok(Self {
            inner,
            traj: traj.inner.clone(),
        })
    }
}

#[pymethods]
impl PyController {
    /// Number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.n_joints()
    }

    /// The desired trajectory.
    #[getter]
    fn trajectory(&self) -> PyTrajectory {
        PyTrajectory {
            inner: self.traj.clone(),
        }
    }

    /// Pickles the controller with its state (filter states, ``qd_r``, ``d_hat``): an
    /// unpickled copy continues a run where this one is.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let me = slf.try_borrow().map_err(|_| in_use())?;
        let bytes = encode(&(&me.inner, &me.traj))?;
        let ctor = py
            .import("dobkit._core")?
            .getattr("_controller_from_bytes")?;
        PyTuple::new(py, [ctor, (bytes,).into_pyobject(py)?.into_any()])
    }

    /// Starts a run at ``(q0, qd0)`` (DOB: ``qd_r = qd0``, no disturbance estimate).
    fn reset(slf: &Bound<'_, Self>, q0: &Bound<'_, PyAny>, qd0: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut me = slf.try_borrow_mut().map_err(|_| in_use())?;
        let (q0, qd0) = (me.joints(q0, "q0")?, me.joints(qd0, "qd0")?);
        me.inner.reset(&q0, &qd0);
        Ok(())
    }

    /// The torque for the sample at ``t`` (then the controller's state advances by ``dt``).
    fn step<'py>(
        slf: &Bound<'py, Self>,
        t: f64,
        q: &Bound<'py, PyAny>,
        qd: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let mut me = slf.try_borrow_mut().map_err(|_| in_use())?;
        if !t.is_finite() {
            return Err(InvalidValueError::new_err(format!(
                "step: t = {t} is not finite"
            )));
        }
        let (q, qd) = (me.joints(q, "q")?, me.joints(qd, "qd")?);
        let desired = me.traj.eval(t);
        let u = me.inner.step(&q, &qd, &desired)?;
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            return Err(NumericalError::new_err(format!(
                "step: the torque of joint {i} is {} (the state or the gains overflow)",
                u[i]
            )));
        }
        Ok(PyArray1::from_vec(slf.py(), u))
    }

    /// The fast mode of the sampled velocity feedback on ``robot`` at ``q``.
    ///
    /// ``mu = lambda_max(M(q)^-1 K dt)`` with ``K`` the velocity gains (:attr:`Kv`): over one
    /// sample the velocity error is multiplied by ``I - M^-1 K dt``, so the sampled loop is
    /// stable only for ``mu < 2`` (keep a margin: this freezes ``q``). ``dt <= tau`` does not
    /// ensure it: strong coupling or ``Mbar`` above ``M``'s diagonal raise ``mu``.
    ///
    /// Parameters
    /// ----------
    /// robot : TwoLinkArm or SerialChain
    ///     The (true) robot.
    /// q : array, optional
    ///     Joint positions; the trajectory's start by default.
    ///
    /// Returns
    /// -------
    /// float or None
    ///     ``mu``; None for controllers without a velocity feedback of their own (computed
    ///     torque, PD).
    #[pyo3(signature = (robot, q = None))]
    fn fast_mode_gain(
        &self,
        robot: &Bound<'_, PyAny>,
        q: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Option<f64>> {
        let r = self::robot(robot)?;
        let q = match q {
            Some(q) => self.joints(q, "q")?,
            None => self.traj.eval(0.0).0,
        };
        Ok(self.inner.fast_mode_gain(&r, &q)?)
    }

    /// The sampling time of a controller with state (DOB, passivity), else None.
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.inner.dt()
    }

    /// The DOB's last disturbance estimate (zeros without a DOB).
    #[getter]
    fn d_hat<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.d_hat())
    }

    /// ``K_v`` of eq. (70); for the DOB its sampled velocity gain
    /// ``c = Mbar (1 - e^(-dt/tau)) / dt`` (``Mbar/tau`` of eq. 69 as ``dt -> 0``), the
    /// ``K_v`` of :func:`equivalent_passivity`; None for controllers without one.
    #[getter]
    #[allow(non_snake_case)]
    fn Kv<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyTuple>>> {
        let kv: Vec<f64> = match &self.inner {
            Controller::Dob(d) => d.kv.clone(),
            Controller::Passivity(p) => p.kv.clone(),
            _ => return Ok(None),
        };
        Ok(Some(PyTuple::new(py, kv)?))
    }
}

type Job<'a> = (&'a Robot, &'a Controller, &'a Trajectory, f64, &'a RunSpec);

fn batch_jobs<'a>(
    robots: &'a [Robot],
    ctls: &'a [(Controller, Trajectory)],
    specs: &'a [RunSpec],
    dt: f64,
) -> Vec<Job<'a>> {
    robots
        .iter()
        .zip(ctls)
        .zip(specs)
        .map(|((r, (c, t)), s)| (r, c, t, dt, s))
        .collect()
}

/// Samples of a run of `t_final` at `dt` (a size estimate for [`interruptible`]).
fn run_steps(t_final: f64, dt: f64) -> usize {
    let k = (t_final / dt).round();
    if k.is_finite() && k > 0.0 {
        k.min(usize::MAX as f64) as usize
    } else {
        0
    }
}

fn in_use() -> PyErr {
    InvalidValueError::new_err(
        "the controller is in use (being stepped or pickled by another thread); use a copy \
         (copy.deepcopy) per thread",
    )
}

fn encode<T: serde::Serialize>(value: &T) -> PyResult<Vec<u8>> {
    postcard::to_stdvec(value)
        .map_err(|e| InvalidValueError::new_err(format!("pickling failed: {e}")))
}

fn decode<'a, T: serde::Deserialize<'a>>(bytes: &'a [u8], what: &str) -> PyResult<T> {
    let bad = |why: String| {
        InvalidValueError::new_err(format!("{what}: not a dobkit pickle of one ({why})"))
    };
    let (value, rest) = postcard::take_from_bytes(bytes).map_err(|e| bad(e.to_string()))?;
    if !rest.is_empty() {
        return Err(bad(format!("{} bytes left over", rest.len())));
    }
    Ok(value)
}

/// Rebuilds a pickled :class:`Trajectory`.
#[pyfunction]
fn _trajectory_from_bytes(bytes: &[u8]) -> PyResult<PyTrajectory> {
    let inner: Trajectory = decode(bytes, "trajectory")?;
    Ok(PyTrajectory {
        inner: inner.revalidated()?,
    })
}

/// Rebuilds a pickled tracking controller of the right class, state included.
#[pyfunction]
fn _controller_from_bytes<'py>(py: Python<'py>, bytes: &[u8]) -> PyResult<Bound<'py, PyAny>> {
    let (inner, traj): (Controller, Trajectory) = decode(bytes, "controller")?;
    let (inner, traj) = (inner.revalidated()?, traj.revalidated()?);
    if traj.n_joints() != inner.n_joints() {
        return Err(DimensionError::new_err(
            "controller: the trajectory's joints differ from the controller's",
        ));
    }
    let kind = match &inner {
        Controller::Dob(_) => 0,
        Controller::Passivity(_) => 1,
        Controller::ComputedTorque(_) => 2,
        Controller::Pd(_) => 3,
    };
    let base = PyClassInitializer::from(PyController { inner, traj });
    Ok(match kind {
        0 => Bound::new(py, base.add_subclass(PyDob))?.into_any(),
        1 => Bound::new(py, base.add_subclass(PyPassivity))?.into_any(),
        2 => Bound::new(py, base.add_subclass(PyComputedTorque))?.into_any(),
        _ => Bound::new(py, base.add_subclass(PyPd))?.into_any(),
    })
}

fn gains(zeta: &Bound<'_, PyAny>, lam: &Bound<'_, PyAny>, n: usize) -> PyResult<Tracking> {
    Ok(Tracking::new(
        per_joint(zeta, n, "zeta")?,
        per_joint(lam, n, "lam")?,
    )?)
}

fn model(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Robot>> {
    obj.filter(|m| !m.is_none()).map(robot).transpose()
}

/// The DOB-based robot tracking controller of sections 4.1-4.3.
///
/// Parameters
/// ----------
/// mbar : float or array
///     Diagonal ``Mbar`` (eq. 64), the constant part of the inertia, per joint.
/// tau : float or array
///     Time constants of the per-joint ``Q = 1/(tau s + 1)`` (eq. 67).
/// zeta, lam : float or array
///     Damping ``Z`` and bandwidth ``Lambda`` of the tracking law (eq. 71).
/// trajectory : Trajectory
///     The desired motion (its joint count sets the controller's).
/// model : TwoLinkArm or SerialChain, optional
///     Estimated model for the feedforward of eq. (66); ``None`` (default) is the Remark of
///     section 4.4 (all nonlinear terms left to the DOB).
/// dt : float
///     Sampling time: the DOB filter is stepped by exact zero-order hold; ``dt <= tau`` is
///     required (the filter must be sampled at least once per time constant). It is not
///     enough for a stable sampled loop on a coupled robot: check
///     :meth:`~TrackingController.fast_mode_gain` ``< 2`` along the motion.
#[pyclass(extends = PyController, module = "dobkit._core", name = "DobTrackingController")]
pub struct PyDob;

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
        trajectory: &PyTrajectory,
        model: Option<&Bound<'_, PyAny>>,
        dt: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let n = trajectory.inner.n_joints();
        let c = DobTracking::new(
            per_joint(mbar, n, "mbar")?,
            per_joint(tau, n, "tau")?,
            gains(zeta, lam, n)?,
            self::model(model)?,
            dt,
        )?;
        Ok(
            PyClassInitializer::from(PyController::with(Controller::Dob(c), trajectory)?)
                .add_subclass(Self),
        )
    }
}

/// The passivity-based controller of eq. (70):
/// ``u = M_hat qdd_r + C_hat qd_r + G_hat - K_v (qd - qd_r)``, ``qd_r' = qdd_r``.
///
/// Build the one equal to a DOB controller with :func:`equivalent_passivity`; constructed
/// directly, its integrator takes forward-Euler steps of ``dt``.
#[pyclass(extends = PyController, module = "dobkit._core", name = "PassivityController")]
pub struct PyPassivity;

#[pymethods]
impl PyPassivity {
    #[new]
    #[pyo3(signature = (Kv, zeta, lam, trajectory, *, mbar, model = None, dt))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        Kv: &Bound<'_, PyAny>,
        zeta: &Bound<'_, PyAny>,
        lam: &Bound<'_, PyAny>,
        trajectory: &PyTrajectory,
        mbar: &Bound<'_, PyAny>,
        model: Option<&Bound<'_, PyAny>>,
        dt: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let n = trajectory.inner.n_joints();
        let c = Passivity::new(
            per_joint(Kv, n, "Kv")?,
            gains(zeta, lam, n)?,
            self::model(model)?,
            per_joint(mbar, n, "mbar")?,
            dt,
        )?;
        Ok(
            PyClassInitializer::from(PyController::with(Controller::Passivity(c), trajectory)?)
                .add_subclass(Self),
        )
    }
}

/// Computed torque without a DOB: ``u = M_hat u_a + C_hat qd + G_hat`` with the tracking law
/// of eq. (71) as ``u_a`` (the baseline the DOB is measured against).
#[pyclass(extends = PyController, module = "dobkit._core", name = "ComputedTorqueController")]
pub struct PyComputedTorque;

#[pymethods]
impl PyComputedTorque {
    #[new]
    #[pyo3(signature = (zeta, lam, trajectory, *, model))]
    fn new(
        zeta: &Bound<'_, PyAny>,
        lam: &Bound<'_, PyAny>,
        trajectory: &PyTrajectory,
        model: &Bound<'_, PyAny>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let n = trajectory.inner.n_joints();
        let c = ComputedTorque::new(gains(zeta, lam, n)?, robot(model)?)?;
        Ok(PyClassInitializer::from(PyController::with(
            Controller::ComputedTorque(c),
            trajectory,
        )?)
        .add_subclass(Self))
    }
}

/// Independent-joint PD ``u = K_p (q_d - q) + K_d (qd_d - qd)``, plus ``G_hat(q)`` when a
/// model is given.
#[pyclass(extends = PyController, module = "dobkit._core", name = "PdController")]
pub struct PyPd;

#[pymethods]
impl PyPd {
    #[new]
    #[pyo3(signature = (kp, kd, trajectory, *, model = None))]
    fn new(
        kp: &Bound<'_, PyAny>,
        kd: &Bound<'_, PyAny>,
        trajectory: &PyTrajectory,
        model: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let n = trajectory.inner.n_joints();
        let c = Pd::new(
            per_joint(kp, n, "kp")?,
            per_joint(kd, n, "kd")?,
            self::model(model)?,
        )?;
        Ok(
            PyClassInitializer::from(PyController::with(Controller::Pd(c), trajectory)?)
                .add_subclass(Self),
        )
    }
}

/// The passivity controller equal to ``dob`` (section 4.4), sampled: ``K_v`` the DOB's velocity
/// gain ``Mbar (1 - e^(-dt/tau)) / dt`` (eq. 69's ``Mbar/tau`` as ``dt -> 0``), a forward-Euler
/// ``qd_r`` integrator, and the initial ``qd_r`` that makes
/// the two produce the same torques from the current state on.
#[pyfunction]
pub(crate) fn equivalent_passivity(
    py: Python<'_>,
    dob: PyRef<'_, PyDob>,
) -> PyResult<Py<PyPassivity>> {
    let base = dob.as_super();
    let Controller::Dob(d) = &base.inner else {
        return Err(InvalidValueError::new_err(
            "equivalent_passivity needs a DobTrackingController",
        ));
    };
    let init = PyClassInitializer::from(PyController {
        inner: Controller::Passivity(control::equivalent_passivity(d)),
        traj: base.traj.clone(),
    })
    .add_subclass(PyPassivity);
    Py::new(py, init)
}

/// The options of a run, parsed from the keyword arguments of `simulate`.
#[allow(clippy::too_many_arguments)]
fn run_spec(
    n: usize,
    t_final: f64,
    q0: Option<&Bound<'_, PyAny>>,
    qd0: Option<&Bound<'_, PyAny>>,
    start: &Trajectory,
    constant: Option<&Bound<'_, PyAny>>,
    coulomb: Option<&Bound<'_, PyAny>>,
    viscous: Option<&Bound<'_, PyAny>>,
    integrator: &str,
    torque_limit: Option<&Bound<'_, PyAny>>,
    record: [bool; 5],
) -> PyResult<RunSpec> {
    let opt = |o: Option<&Bound<'_, PyAny>>, what: &str| -> PyResult<Vec<f64>> {
        o.filter(|v| !v.is_none())
            .map(|v| per_joint(v, n, what))
            .transpose()
            .map(Option::unwrap_or_default)
    };
    let start = match (q0.filter(|v| !v.is_none()), qd0.filter(|v| !v.is_none())) {
        (None, None) => None,
        (a, b) => {
            let (qs, qds, _) = start.eval(0.0);
            Some((
                a.map(|v| per_joint(v, n, "q0")).transpose()?.unwrap_or(qs),
                b.map(|v| per_joint(v, n, "qd0"))
                    .transpose()?
                    .unwrap_or(qds),
            ))
        }
    };
    let integrator = match integrator {
        "rk4" => Integrator::RK4,
        "semi_implicit_euler" => Integrator::SemiImplicitEuler,
        other => {
            return Err(InvalidValueError::new_err(format!(
                "integrator must be 'rk4' or 'semi_implicit_euler', got {other:?}"
            )))
        }
    };
    Ok(RunSpec {
        t_final,
        start,
        disturbance: Disturbance {
            constant: opt(constant, "constant")?,
            coulomb: opt(coulomb, "coulomb")?,
            viscous: opt(viscous, "viscous")?,
        },
        integrator,
        torque_limit: torque_limit
            .filter(|v| !v.is_none())
            .map(|v| per_joint(v, n, "torque_limit"))
            .transpose()?,
        record,
        stop: crate::exec::Stop::default(),
    })
}

/// The runs' arrays, moved into numpy (not copied): `(n_joints, N)` for one unstacked run,
/// else `(n_runs, n_joints, N)`.
fn run_dict(
    py: Python<'_>,
    run: TrackingRun,
    record: [bool; 5],
    stacked: bool,
) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let (runs, n, len) = (run.runs, run.n, run.t.len());
    d.set_item("t", PyArray1::from_vec(py, run.t))?;
    let fields = [run.q, run.qd, run.tau, run.e, run.d_hat];
    for ((name, v), keep) in run::SIGNALS.iter().zip(fields).zip(record) {
        if !keep {
            continue;
        }
        let flat = PyArray1::from_vec(py, v);
        if stacked {
            d.set_item(*name, flat.reshape([runs, n, len])?)?;
        } else {
            d.set_item(*name, flat.reshape([n, len])?)?;
        }
    }
    Ok(d)
}

/// Closed-loop run in Rust: the torque held over each step, the robot integrated by RK4 (or
/// semi-implicit Euler).
///
/// Parameters
/// ----------
/// robot : TwoLinkArm or SerialChain
///     The true robot (model error: a controller model that differs from it).
/// controller : TrackingController
///     Copied and reset at ``(q0, qd0)`` (the trajectory's start by default).
/// trajectory : Trajectory, optional
///     Replaces the controller's trajectory.
/// t_final, dt : float
/// constant, coulomb, viscous : float or array, optional
///     Disturbance torques on the robot ``d = constant + coulomb sign(qd) + viscous qd``
///     (the robot gets ``u - d``: friction opposes the motion).
/// integrator : {"rk4", "semi_implicit_euler"}
/// torque_limit : float or array, optional
///     Symmetric limits; the applied (clipped) torque is what ``tau`` records.
/// signals : sequence of str, optional
///     The signals to return, of ``("q", "qd", "tau", "e", "d_hat")`` (all by default); a
///     large batch that needs only the tracking errors asks for ``("e",)``.
///
/// Returns
/// -------
/// dict
///     ``t`` (N,), ``q``, ``qd``, ``tau``, ``e = q - q_d``, ``d_hat`` as ``(n_joints, N)``
///     (those of ``signals``).
///     ``d_hat`` has Fig. 2's sign (the DOB's plant sees ``u + d_in``): a load ``d`` of eq.
///     (63) is estimated as ``-d``.
#[pyfunction]
#[pyo3(signature = (robot, controller, trajectory = None, *, t_final, dt, q0 = None, qd0 = None,
                    constant = None, coulomb = None, viscous = None, integrator = "rk4",
                    torque_limit = None, signals = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate<'py>(
    py: Python<'py>,
    robot: &Bound<'py, PyAny>,
    controller: PyRef<'py, PyController>,
    trajectory: Option<PyRef<'py, PyTrajectory>>,
    t_final: f64,
    dt: f64,
    q0: Option<&Bound<'py, PyAny>>,
    qd0: Option<&Bound<'py, PyAny>>,
    constant: Option<&Bound<'py, PyAny>>,
    coulomb: Option<&Bound<'py, PyAny>>,
    viscous: Option<&Bound<'py, PyAny>>,
    integrator: &str,
    torque_limit: Option<&Bound<'py, PyAny>>,
    signals: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let record = signal_mask(signals, &run::SIGNALS, "signals")?;
    let r = self::robot(robot)?;
    let traj = trajectory.map_or_else(|| controller.traj.clone(), |t| t.inner.clone());
    let n = r.n_joints();
    let spec = run_spec(
        n,
        t_final,
        q0,
        qd0,
        &traj,
        constant,
        coulomb,
        viscous,
        integrator,
        torque_limit,
        record,
    )?;
    let ctl = controller.inner.clone();
    // The run works on a copy: release the borrow, so that another thread may reset or step
    // the controller meanwhile (it used to raise "Already borrowed").
    drop(controller);
    let steps = run_steps(t_final, dt);
    let run = interruptible(py, steps, |stop| {
        let spec = RunSpec {
            stop: stop.clone(),
            ..spec
        };
        run::run(&r, &ctl, &traj, dt, &spec)
    })??;
    run_dict(py, run, record, false)
}

/// Many closed-loop runs in parallel in Rust (rayon, GIL released): one per
/// ``(robot, controller)`` pair, the same options for all. Returns the arrays of
/// :func:`simulate` stacked as ``(n_runs, n_joints, N)``; the numbers do not depend on
/// ``threads``. ``out``, a dict of C-contiguous float64 ``(n_runs, n_joints, N)`` arrays
/// (one per recorded signal, e.g. the result of an earlier batch), is written in place and
/// returned: reused memory needs no fresh pages.
#[pyfunction]
#[pyo3(name = "simulate_robots", signature = (robots, controllers, *, t_final, dt, q0 = None, qd0 = None, constant = None,
                    coulomb = None, viscous = None, integrator = "rk4", torque_limit = None,
                    signals = None, threads = None, out = None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_robots<'py>(
    py: Python<'py>,
    robots: Vec<Bound<'py, PyAny>>,
    controllers: Vec<PyRef<'py, PyController>>,
    t_final: f64,
    dt: f64,
    q0: Option<&Bound<'py, PyAny>>,
    qd0: Option<&Bound<'py, PyAny>>,
    constant: Option<&Bound<'py, PyAny>>,
    coulomb: Option<&Bound<'py, PyAny>>,
    viscous: Option<&Bound<'py, PyAny>>,
    integrator: &str,
    torque_limit: Option<&Bound<'py, PyAny>>,
    signals: Option<&Bound<'py, PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    out: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let record = signal_mask(signals, &run::SIGNALS, "signals")?;
    let threads = threads.map(super::sim::thread_count).transpose()?;
    if robots.len() != controllers.len() || robots.is_empty() {
        return Err(DimensionError::new_err(format!(
            "simulate_robots: {} robots for {} controllers (need the same, at least one)",
            robots.len(),
            controllers.len()
        )));
    }
    let rs = robots.iter().map(robot).collect::<PyResult<Vec<_>>>()?;
    let n = rs[0].n_joints();
    if let Some(i) = rs.iter().position(|r| r.n_joints() != n) {
        return Err(DimensionError::new_err(format!(
            "simulate_robots: robot {i} has {} joints, robot 0 has {n}",
            rs[i].n_joints()
        )));
    }
    let specs = controllers
        .iter()
        .map(|c| {
            run_spec(
                n,
                t_final,
                q0,
                qd0,
                &c.traj,
                constant,
                coulomb,
                viscous,
                integrator,
                torque_limit,
                record,
            )
        })
        .collect::<PyResult<Vec<_>>>()?;
    let ctls: Vec<(Controller, Trajectory)> = controllers
        .iter()
        .map(|c| (c.inner.clone(), c.traj.clone()))
        .collect();
    drop(controllers); // the runs work on copies: no borrow held while the GIL is released
    let steps = run_steps(t_final, dt).saturating_mul(rs.len());
    let with_stop = |stop: &crate::exec::Stop| -> Vec<RunSpec> {
        specs
            .iter()
            .map(|s| RunSpec {
                stop: stop.clone(),
                ..s.clone()
            })
            .collect()
    };
    let Some(out) = out else {
        let runs = interruptible(py, steps, |stop| {
            let specs = with_stop(stop);
            run::run_batch(&batch_jobs(&rs, &ctls, &specs, dt), threads)
        })??;
        return run_dict(py, runs, record, true);
    };
    // caller-owned (n_runs, n_joints, N) float64 arrays, one per recorded signal
    let mut arrays = Vec::new();
    for (name, keep) in run::SIGNALS.iter().zip(record) {
        if !keep {
            continue;
        }
        let a = out.get_item(*name)?.ok_or_else(|| {
            InvalidValueError::new_err(format!("out has no array for the recorded signal {name:?}"))
        })?;
        let a = a.cast_into::<PyArray3<f64>>().map_err(|_| {
            InvalidValueError::new_err(format!(
                "out[{name:?}] must be a float64 array of shape (n_runs, n_joints, N)"
            ))
        })?;
        // (n_runs, n_joints) here, N by the total length in the core
        if a.shape()[..2] != [rs.len(), n] {
            return Err(DimensionError::new_err(format!(
                "out[{name:?}] has shape {:?}, expected ({}, {n}, N)",
                a.shape(),
                rs.len()
            )));
        }
        arrays.push((*name, a));
    }
    let mut views = Vec::with_capacity(arrays.len());
    for (name, a) in &arrays {
        let view = a.try_readwrite().map_err(|_| {
            InvalidValueError::new_err(format!("out[{name:?}] is not writeable (or is aliased)"))
        })?;
        if !view.is_c_contiguous() {
            return Err(InvalidValueError::new_err(format!(
                "out[{name:?}] must be C-contiguous"
            )));
        }
        views.push(view);
    }
    let mut slices = Vec::with_capacity(views.len());
    for ((name, _), v) in arrays.iter().zip(views.iter_mut()) {
        slices.push(v.as_slice_mut().map_err(|_| {
            InvalidValueError::new_err(format!("out[{name:?}] must be C-contiguous"))
        })?);
    }
    // the arrays in the order of the recorded signals; empty for the others
    let mut slices = slices.into_iter();
    let mut fields: [&mut [f64]; 5] = [(); 5].map(|_| &mut [][..]);
    for (f, keep) in fields.iter_mut().zip(record) {
        if keep {
            if let Some(s) = slices.next() {
                *f = s;
            }
        }
    }
    let t = interruptible(py, steps, |stop| {
        let specs = with_stop(stop);
        run::run_batch_into(&batch_jobs(&rs, &ctls, &specs, dt), threads, fields)
    })??;
    drop(views);
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, t))?;
    for (name, a) in arrays {
        d.set_item(name, a)?;
    }
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTrajectory>()?;
    m.add_class::<PyController>()?;
    m.add_function(wrap_pyfunction!(_trajectory_from_bytes, m)?)?;
    m.add_function(wrap_pyfunction!(_controller_from_bytes, m)?)?;
    m.add_class::<PyDob>()?;
    m.add_class::<PyPassivity>()?;
    m.add_class::<PyComputedTorque>()?;
    m.add_class::<PyPd>()?;
    m.add_function(wrap_pyfunction!(equivalent_passivity, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_robots, m)?)?;
    Ok(())
}
