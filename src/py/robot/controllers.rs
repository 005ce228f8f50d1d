//! The tracking controllers of section 4 (DOB, passivity, computed torque, PD) and the
//! equivalence of section 4.4.

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use super::models::robot;
use super::trajectory::PyTrajectory;
use super::{decode, encode, per_joint};
use crate::py::convert::real_matrix;
use crate::py::convert::real_vec;
use crate::py::errors::to_py;
use crate::py::errors::{DimensionError, InvalidValueError, NumericalError};
use crate::py::lti::system_tf;
use crate::robot::control::{
    self, AdaptivePassivity, ComputedTorque, Controller, DobTracking, Passivity, Pd, Tracking,
};
use crate::robot::regressor::PER_LINK;
use crate::robot::{Robot, Trajectory};
use crate::tf::TransferFunction;
use pyo3::exceptions::PyTypeError;

/// The interface shared by the tracking controllers: ``reset(q0, qd0)``, then
/// ``step(t, q, qd) -> tau`` once per sample, the desired trajectory evaluated at ``t``.
///
/// Examples
/// --------
/// >>> from dobkit import robots
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
/// >>> dob = robots.DobTrackingController(
/// ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
/// ... )
/// >>> dob.reset([0.0, 0.0], [0.0, 0.0])
/// >>> tau = dob.step(0.0, [0.0, 0.0], [0.0, 0.0])  # one sample's torque
/// >>> tau.shape
/// (2,)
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
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    /// >>> dob = robots.DobTrackingController(
    /// ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    /// ... )
    /// >>> dob.reset([0.0, 0.0], [0.4, 0.3])  # the state the run starts from
    /// >>> dob.step(0.0, [0.0, 0.0], [0.4, 0.3]).shape
    /// (2,)
    fn reset(slf: &Bound<'_, Self>, q0: &Bound<'_, PyAny>, qd0: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut me = slf.try_borrow_mut().map_err(|_| in_use())?;
        let (q0, qd0) = (me.joints(q0, "q0")?, me.joints(qd0, "qd0")?);
        me.inner.reset(&q0, &qd0);
        Ok(())
    }

    /// The torque for the sample at ``t`` (then the controller's state advances by ``dt``).
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    /// >>> dob = robots.DobTrackingController(
    /// ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    /// ... )
    /// >>> dob.reset([0.0, 0.0], [0.0, 0.0])
    /// >>> taus = [dob.step(k * 1e-3, [0.0, 0.0], [0.0, 0.0]) for k in range(3)]
    /// >>> len(taus), taus[0].shape
    /// (3, (2,))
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
        let u = me.inner.step(&q, &qd, &desired).map_err(to_py)?;
        if let Some(i) = u.iter().position(|v| !v.is_finite()) {
            return Err(NumericalError::new_err(format!(
                "step: the torque of joint {i} is {} (the state or the gains overflow)",
                u[i]
            )));
        }
        Ok(PyArray1::from_vec(slf.py(), u))
    }

    /// The fast mode of the sampled loop on ``robot`` at ``q``.
    ///
    /// Over one sample the held torque holds ``-D qd``, so the velocity error is multiplied by
    /// ``I - dt M(q)^-1 D``, and the sampled loop is stable only for ``mu = max |lambda_i(dt
    /// M^-1 D)| < 2`` (keep a margin: this freezes ``q``). For the DOB and passivity
    /// controllers ``D = K + M_ff G``: ``K`` the velocity gains (:attr:`Kv`), ``G`` the
    /// tracking law's own gain on ``e_dot`` (``2 zeta lam`` of eq. 71, ``-a1`` of eq. 73's
    /// ``a0 e + a1 e_dot``) and ``M_ff`` the model's ``M_hat(q)``, or ``Mbar`` without a
    /// model; for the adaptive controller ``D = K_d + M_hat Lambda``. ``dt <= tau`` does not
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
    ///
    /// Examples
    /// --------
    /// >>> from dobkit import robots
    /// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
    /// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
    /// >>> dob = robots.DobTrackingController(
    /// ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
    /// ... )
    /// >>> mu = dob.fast_mode_gain(arm, [0.0, 0.0])
    /// >>> bool(0.0 < mu < 2.0)  # the sampled velocity loop is stable
    /// True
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
        self.inner.fast_mode_gain(&r, &q).map_err(to_py)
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
    /// ``K_v`` of :func:`equivalent_passivity`; ``K_d`` for the adaptive controller; None for
    /// controllers without one.
    #[getter(Kv)]
    fn kv<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyTuple>>> {
        let kv: Vec<f64> = match &self.inner {
            Controller::Dob(d) => d.kv.clone(),
            Controller::Passivity(p) => p.kv.clone(),
            Controller::Adaptive(a) => a.kd.clone(),
            _ => return Ok(None),
        };
        Ok(Some(PyTuple::new(py, kv)?))
    }
}

pub(super) fn in_use() -> PyErr {
    InvalidValueError::new_err(
        "the controller is in use (being stepped or pickled by another thread); use a copy \
         (copy.deepcopy) per thread",
    )
}

/// Rebuilds a pickled tracking controller of the right class, state included.
#[pyfunction]
fn _controller_from_bytes<'py>(py: Python<'py>, bytes: &[u8]) -> PyResult<Bound<'py, PyAny>> {
    let (inner, traj): (Controller, Trajectory) = decode(bytes, "controller")?;
    let (inner, traj) = (
        inner.revalidated().map_err(to_py)?,
        traj.revalidated().map_err(to_py)?,
    );
    if traj.n_joints() != inner.n_joints() {
        return Err(DimensionError::new_err(
            "controller: the trajectory's joints differ from the controller's",
        ));
    }
    controller_object(py, inner, traj)
}

/// `inner` with its trajectory as an object of its Python class.
pub(super) fn controller_object(
    py: Python<'_>,
    inner: Controller,
    traj: Trajectory,
) -> PyResult<Bound<'_, PyAny>> {
    let kind = match &inner {
        Controller::Dob(_) => 0,
        Controller::Passivity(_) => 1,
        Controller::ComputedTorque(_) => 2,
        Controller::Pd(_) => 3,
        Controller::Adaptive(_) => 4,
    };
    let base = PyClassInitializer::from(PyController { inner, traj });
    Ok(match kind {
        0 => Bound::new(py, base.add_subclass(PyDobTracking))?.into_any(),
        1 => Bound::new(py, base.add_subclass(PyPassivity))?.into_any(),
        2 => Bound::new(py, base.add_subclass(PyComputedTorque))?.into_any(),
        3 => Bound::new(py, base.add_subclass(PyPd))?.into_any(),
        _ => Bound::new(py, base.add_subclass(PyAdaptive))?.into_any(),
    })
}

/// One transfer function for every joint, or one per joint, as descending `[num, den]`
/// pairs; continuous time (dobkit samples the law at the controller's `dt`).
fn per_joint_tf(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<[Vec<f64>; 2]>> {
    let pair = |g: TransferFunction, name: String| -> PyResult<[Vec<f64>; 2]> {
        if g.is_discrete() {
            return Err(InvalidValueError::new_err(format!(
                "{name} must be a continuous-time transfer function: dobkit samples eq. (73) at the controller's dt"
            )));
        }
        Ok([g.num().to_descending(), g.den().to_descending()])
    };
    if obj.is_instance_of::<pyo3::types::PyString>() {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected a transfer function or one per joint, got a str"
        )));
    }
    match system_tf(obj) {
        Ok(g) => {
            let one = pair(g, what.to_string())?;
            return Ok(vec![one; n]);
        }
        // a system object that is not a SISO transfer function (e.g. MIMO): its own error
        Err(e) if obj.hasattr("ninputs")? || obj.hasattr("num")? => return Err(e),
        Err(_) => {}
    }
    let items: Vec<Bound<'_, PyAny>> = match obj.try_iter() {
        Ok(it) => it.collect::<PyResult<_>>()?,
        Err(_) => {
            return Err(PyTypeError::new_err(format!(
                "{what}: expected a transfer function or one per joint, got {}",
                obj.get_type().name()?
            )))
        }
    };
    if items.len() != n {
        return Err(DimensionError::new_err(format!(
            "{what}: expected one transfer function or {n} (one per joint), got {}",
            items.len()
        )));
    }
    items
        .iter()
        .enumerate()
        .map(|(i, item)| pair(system_tf(item)?, format!("{what}[{i}]")))
        .collect()
}

/// The tracking law: eq. (71) from `zeta`, `lam`, or eq. (73) from `F1` (and `F2`, by
/// default `1/s^2`: the exact feedforward `qdd_d`), sampled at `dt`.
fn tracking_law<'py>(
    zeta: Option<&Bound<'py, PyAny>>,
    lam: Option<&Bound<'py, PyAny>>,
    f1: Option<&Bound<'py, PyAny>>,
    f2: Option<&Bound<'py, PyAny>>,
    n: usize,
    dt: Option<f64>,
    dt_only_for_73: bool,
) -> PyResult<Tracking> {
    let some = |o: Option<&Bound<'py, PyAny>>| o.filter(|v| !v.is_none()).cloned();
    match (some(zeta), some(lam), some(f1), some(f2)) {
        (Some(z), Some(l), None, None) => {
            if dt_only_for_73 && dt.is_some() {
                return Err(InvalidValueError::new_err(
                    "dt is the sampling time of eq. (73)'s filters (F1=): eq. (71) has none",
                ));
            }
            Ok(
                Tracking::new(per_joint(&z, n, "zeta")?, per_joint(&l, n, "lam")?)
                    .map_err(to_py)?,
            )
        }
        (None, None, Some(f1), f2) => {
            let dt = dt.ok_or_else(|| {
                InvalidValueError::new_err("eq. (73): F1's filters need the sampling time dt")
            })?;
            let f2 = match f2 {
                Some(f) => per_joint_tf(&f, n, "F2")?,
                None => vec![[vec![1.0], vec![1.0, 0.0, 0.0]]; n],
            };
            Ok(Tracking::linear(per_joint_tf(&f1, n, "F1")?, f2, dt).map_err(to_py)?)
        }
        (None, None, None, Some(_)) => Err(InvalidValueError::new_err(
            "F2 without F1: eq. (73) needs F1 (F2 defaults to 1/s^2)",
        )),
        (z, l, None, None) => Err(InvalidValueError::new_err(format!(
            "the tracking law needs zeta and lam (eq. 71) or F1 (eq. 73); missing {}",
            if z.is_none() && l.is_none() {
                "both zeta and lam"
            } else if z.is_none() {
                "zeta"
            } else {
                "lam"
            }
        ))),
        _ => Err(InvalidValueError::new_err(
            "give either zeta and lam (eq. 71) or F1 and F2 (eq. 73), not both",
        )),
    }
}

fn required<'a, 'py>(
    trajectory: Option<&'a PyRef<'py, PyTrajectory>>,
) -> PyResult<&'a PyRef<'py, PyTrajectory>> {
    trajectory.ok_or_else(|| PyTypeError::new_err("missing required argument 'trajectory'"))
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
/// F1, F2 : transfer function or one per joint, optional
///     Instead of ``zeta``, ``lam``: the general linear law of eq. (73),
///     ``u_a = F1^-1(s) e + F2^-1(s) q_d`` (continuous time; ``F2`` defaults to ``1/s^2``,
///     the feedforward ``qdd_d``). See Notes.
///
/// Notes
/// -----
/// Eq. (73) as built (derived; the paper's "strictly proper and stable" is not met by eq.
/// (71) itself, whose ``F2 = 1/s^2``): with the DOB working, ``(s^2 - F1^-1) e = (F2^-1 -
/// s^2) q_d``, so with ``F1^-1 = n1/d1`` the roots of ``s^2 d1 - n1`` must be in the open
/// left half plane. The same condition makes the passivity form of eq. (70) (which holds for
/// any ``u_a``) give a bounded error, ``e = s d1/(s^2 d1 - n1) e_v + ...``; a law that fails
/// it (e.g. ``F1^-1 = -k``, poles ``+-j sqrt(k)``) is refused, naming the pole. ``F1^-1`` may
/// use ``e`` and ``e_dot`` (``F1`` of relative degree at most 1), ``F2^-1`` up to ``qdd_d``,
/// and the poles of ``F2^-1`` must be stable. Eq. (71) is ``F1 = -1/(2 zeta lam s +
/// lam^2)``, ``F2 = 1/s^2``. Sampled: the polynomial parts act on the sampled ``e``,
/// ``e_dot`` and the exact ``q_d``, ``qd_d``, ``qdd_d``; the strictly proper rest is a filter
/// stepped by zero-order hold, like the DOB filter.
///
/// Examples
/// --------
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
/// >>> dob = robots.DobTrackingController(
/// ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
/// ... )
/// >>> run = robots.simulate(arm, dob, t_final=0.5, dt=1e-3)
/// >>> run["e"].shape  # (joints, samples)
/// (2, 500)
/// >>> bool(np.abs(run["e"]).max() < 0.03)
/// True
///
/// Eq. (71) written as eq. (73) gives the same run:
///
/// >>> F1 = dobkit.tf([-1.0], [2 * 1.0 * 20.0, 20.0**2])  # -1 / (2 zeta lam s + lam^2)
/// >>> general = robots.DobTrackingController(
/// ...     mbar=[0.1, 0.05], tau=0.01, F1=F1, trajectory=traj, dt=1e-3
/// ... )
/// >>> again = robots.simulate(arm, general, t_final=0.5, dt=1e-3)
/// >>> bool(np.abs(again["q"] - run["q"]).max() < 1e-12)
/// True
#[pyclass(extends = PyController, module = "dobkit._core", name = "DobTrackingController")]
pub struct PyDobTracking;

#[pymethods]
impl PyDobTracking {
    #[new]
    #[pyo3(signature = (mbar, tau, zeta = None, lam = None, trajectory = None, *, model = None, dt,
                        F1 = None, F2 = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        mbar: &Bound<'_, PyAny>,
        tau: &Bound<'_, PyAny>,
        zeta: Option<&Bound<'_, PyAny>>,
        lam: Option<&Bound<'_, PyAny>>,
        trajectory: Option<PyRef<'_, PyTrajectory>>,
        model: Option<&Bound<'_, PyAny>>,
        dt: f64,
        F1: Option<&Bound<'_, PyAny>>,
        F2: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let trajectory = required(trajectory.as_ref())?;
        let n = trajectory.inner.n_joints();
        let c = DobTracking::new(
            per_joint(mbar, n, "mbar")?,
            per_joint(tau, n, "tau")?,
            tracking_law(zeta, lam, F1, F2, n, Some(dt), false)?,
            self::model(model)?,
            dt,
        )
        .map_err(to_py)?;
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
/// directly, its integrator takes forward-Euler steps of ``dt``. ``qdd_r = u_a`` is the
/// tracking law of eq. (71) (``zeta``, ``lam``) or of eq. (73) (``F1``, ``F2``, as for
/// :class:`DobTrackingController`): the equivalence of section 4.4 holds for either.
///
/// Examples
/// --------
/// The passivity controller equal to a DOB controller (section 4.4) tracks identically:
///
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
/// >>> dob = robots.DobTrackingController(
/// ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
/// ... )
/// >>> passivity = robots.equivalent_passivity(dob)
/// >>> a = robots.simulate(arm, dob, t_final=0.5, dt=1e-3)
/// >>> b = robots.simulate(arm, passivity, t_final=0.5, dt=1e-3)
/// >>> bool(np.abs(a["q"] - b["q"]).max() < 1e-14)
/// True
#[pyclass(extends = PyController, module = "dobkit._core", name = "PassivityController")]
pub struct PyPassivity;

#[pymethods]
impl PyPassivity {
    #[new]
    #[pyo3(signature = (Kv, zeta = None, lam = None, trajectory = None, *, mbar, model = None, dt,
                        F1 = None, F2 = None))]
    #[allow(non_snake_case, clippy::too_many_arguments)]
    fn new(
        Kv: &Bound<'_, PyAny>,
        zeta: Option<&Bound<'_, PyAny>>,
        lam: Option<&Bound<'_, PyAny>>,
        trajectory: Option<PyRef<'_, PyTrajectory>>,
        mbar: &Bound<'_, PyAny>,
        model: Option<&Bound<'_, PyAny>>,
        dt: f64,
        F1: Option<&Bound<'_, PyAny>>,
        F2: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let trajectory = required(trajectory.as_ref())?;
        let n = trajectory.inner.n_joints();
        let c = Passivity::new(
            per_joint(Kv, n, "Kv")?,
            tracking_law(zeta, lam, F1, F2, n, Some(dt), false)?,
            self::model(model)?,
            per_joint(mbar, n, "mbar")?,
            dt,
        )
        .map_err(to_py)?;
        Ok(
            PyClassInitializer::from(PyController::with(Controller::Passivity(c), trajectory)?)
                .add_subclass(Self),
        )
    }
}

/// Computed torque without a DOB: ``u = M_hat u_a + C_hat qd + G_hat`` with the tracking law
/// of eq. (71) (``zeta``, ``lam``) or eq. (73) (``F1``, ``F2`` and the sampling time ``dt``
/// of their filters, as for :class:`DobTrackingController`) as ``u_a``: the baseline the DOB
/// is measured against.
///
/// Examples
/// --------
/// With the exact model, computed torque tracks to the sampling error:
///
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
/// >>> ctc = robots.ComputedTorqueController(zeta=1.0, lam=20.0, trajectory=traj, model=arm)
/// >>> run = robots.simulate(arm, ctc, t_final=0.5, dt=1e-3)
/// >>> bool(np.abs(run["e"]).max() < 1e-5)
/// True
#[pyclass(extends = PyController, module = "dobkit._core", name = "ComputedTorqueController")]
pub struct PyComputedTorque;

#[pymethods]
impl PyComputedTorque {
    #[new]
    #[pyo3(signature = (zeta = None, lam = None, trajectory = None, *, model, F1 = None, F2 = None,
                        dt = None))]
    #[allow(non_snake_case)]
    fn new(
        zeta: Option<&Bound<'_, PyAny>>,
        lam: Option<&Bound<'_, PyAny>>,
        trajectory: Option<PyRef<'_, PyTrajectory>>,
        model: &Bound<'_, PyAny>,
        F1: Option<&Bound<'_, PyAny>>,
        F2: Option<&Bound<'_, PyAny>>,
        dt: Option<f64>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let trajectory = required(trajectory.as_ref())?;
        let n = trajectory.inner.n_joints();
        let c = ComputedTorque::new(tracking_law(zeta, lam, F1, F2, n, dt, true)?, robot(model)?)
            .map_err(to_py)?;
        Ok(PyClassInitializer::from(PyController::with(
            Controller::ComputedTorque(c),
            trajectory,
        )?)
        .add_subclass(Self))
    }
}

/// Independent-joint PD ``u = K_p (q_d - q) + K_d (qd_d - qd)``, plus ``G_hat(q)`` when a
/// model is given.
///
/// Examples
/// --------
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
/// >>> pd = robots.PdController(kp=[100.0, 50.0], kd=[20.0, 10.0], trajectory=traj, model=arm)
/// >>> run = robots.simulate(arm, pd, t_final=0.5, dt=1e-3)
/// >>> bool(np.abs(run["e"][:, -1]).max() < 0.01)
/// True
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
        )
        .map_err(to_py)?;
        Ok(
            PyClassInitializer::from(PyController::with(Controller::Pd(c), trajectory)?)
                .add_subclass(Self),
        )
    }
}

/// The adaptive passivity-based controller of Slotine and Li (ref. [8] of the paper): the
/// extension of section 4.4, the passivity controller of eq. (70) with a parameter update law
/// that estimates the inertial parameters of ``M(q)``, ``C(q, qd) qd`` and ``G(q)``.
///
/// ``tau = Y(q, qd, qd_r, qdd_r) theta_hat + A qdd_r - K_d s`` and
/// ``theta_hat' = -Gamma Y^T s``, with ``e = q - q_d``, ``qd_r = qd_d - Lambda e``,
/// ``qdd_r = qdd_d - Lambda e_dot``, ``s = qd - qd_r``, ``Y`` the regressor of
/// :meth:`SerialChain.regressor` and ``A`` the model's armature (known, not adapted).
///
/// Parameters
/// ----------
/// model : SerialChain or TwoLinkArm
///     The model: its kinematics, gravity and armature are taken as known, its inertial
///     parameters (:meth:`SerialChain.parameters`) are the initial estimate ``theta_hat(0)``.
/// lam : float or array
///     ``Lambda`` per joint, 1/s: the error ``e`` converges like ``e_dot = -Lambda e`` on
///     ``s = 0``.
/// K_d : float or array
///     The gain on ``s`` per joint, N m s/rad.
/// Gamma : float, (10 n,) array or (10 n, 10 n) array
///     The adaptation gain: a scalar times the identity, a diagonal, or a symmetric positive
///     definite matrix, in the units of ``theta`` squared per (N m s).
/// trajectory : Trajectory
///     The desired motion.
/// dt : float
///     Sampling time: the torque is held over each step and the update integrates the held
///     ``-Gamma Y^T s`` exactly, ``theta_hat += -dt Gamma Y^T s``.
///
/// Notes
/// -----
/// With ``V = (s^T M s + theta_tilde^T Gamma^-1 theta_tilde) / 2`` and the skew-symmetry of
/// ``Mdot - 2 C`` (the property the passivity argument of section 4.4 rests on),
/// ``V' = -s^T K_d s``: ``s`` and so ``e`` converge to zero. ``theta_hat`` converges to the
/// truth only in the directions the trajectory excites; ``Y theta_hat`` converges to the
/// torque along it. Disturbances outside the model (friction, loads) are not estimated: the
/// feedback fights them and they enter the parameter update, where the DOB controller
/// estimates them (its tracking error does not change with a constant load; this one's
/// does, by how much depends on how well the gravity terms can mimic the load).
/// The sampled velocity feedback, ``-K_d qd`` and the ``-M_hat Lambda qd`` inside ``Y
/// theta_hat``, has a fast mode (:meth:`~TrackingController.fast_mode_gain`: ``max |lambda_i|``
/// of ``dt M^-1 (K_d + M_hat Lambda)``, about ``dt (lambda_max(M^-1 K_d) + Lambda)``), which
/// must stay below 2.
///
/// Examples
/// --------
/// The two-link arm with a model 30 % too light: the estimate learns the torque.
///
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> chain = arm.to_chain()
/// >>> guess = chain.from_parameters(0.7 * chain.parameters())
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.8, 0.6], w=[2.0, 3.1])
/// >>> ctl = robots.AdaptivePassivityController(
/// ...     model=guess, lam=10.0, K_d=5.0, Gamma=2.0, trajectory=traj, dt=1e-3
/// ... )
/// >>> run = robots.simulate(arm, ctl, t_final=20.0, dt=1e-3)
/// >>> bool(np.abs(run["e"][:, -2000:]).max() < 0.1 * np.abs(run["e"][:, :2000]).max())
/// True
#[pyclass(extends = PyController, module = "dobkit._core", name = "AdaptivePassivityController")]
pub struct PyAdaptive;

impl PyAdaptive {
    /// The controller, borrowed (no copy of its Gamma).
    fn with<R>(slf: &PyRef<'_, Self>, f: impl FnOnce(&AdaptivePassivity) -> R) -> PyResult<R> {
        match &slf.as_super().inner {
            Controller::Adaptive(c) => Ok(f(c)),
            _ => Err(InvalidValueError::new_err(
                "this AdaptivePassivityController holds another controller",
            )),
        }
    }
}

#[pymethods]
impl PyAdaptive {
    #[new]
    #[pyo3(signature = (model, lam, K_d, Gamma, trajectory, *, dt))]
    #[allow(non_snake_case)]
    fn new(
        model: &Bound<'_, PyAny>,
        lam: &Bound<'_, PyAny>,
        K_d: &Bound<'_, PyAny>,
        Gamma: &Bound<'_, PyAny>,
        trajectory: &PyTrajectory,
        dt: f64,
    ) -> PyResult<PyClassInitializer<Self>> {
        let chain = match robot(model)? {
            Robot::Chain(c) => c,
            Robot::TwoLink(a) => a.to_chain().map_err(to_py)?,
        };
        let n = chain.n_joints();
        let p = PER_LINK * n;
        let g = real_matrix(Gamma, "Gamma")?;
        let gamma: Vec<f64> = match g.shape() {
            (1, 1) => (0..p * p).map(|k| if k % (p + 1) == 0 { g[(0, 0)] } else { 0.0 }).collect(),
            (1, m) if m == p => (0..p * p).map(|k| if k % (p + 1) == 0 { g[(0, k / p)] } else { 0.0 }).collect(),
            (r, c) if r == p && c == p => g.transpose().as_slice().to_vec(),
            shape => {
                return Err(DimensionError::new_err(format!(
                    "Gamma: expected a scalar, {p} diagonal entries or a {p} x {p} matrix (10 parameters per link), got shape {shape:?}"
                )))
            }
        };
        let c = AdaptivePassivity::new(
            chain,
            per_joint(lam, n, "lam")?,
            per_joint(K_d, n, "K_d")?,
            gamma,
            dt,
        )
        .map_err(to_py)?;
        Ok(
            PyClassInitializer::from(PyController::with(Controller::Adaptive(c), trajectory)?)
                .add_subclass(Self),
        )
    }

    /// The current parameter estimate ``theta_hat`` (``10 n``, the order of
    /// :meth:`SerialChain.parameters`); the model's parameters after
    /// :meth:`~TrackingController.reset`.
    #[getter]
    fn theta_hat<'py>(slf: PyRef<'py, Self>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        Self::with(&slf, |c| PyArray1::from_slice(slf.py(), &c.theta_hat))
    }

    /// The model the controller started from (its parameters are ``theta_hat(0)``).
    #[getter]
    fn model(slf: PyRef<'_, Self>) -> PyResult<Py<PyAny>> {
        let chain = Self::with(&slf, |c| c.model.clone())?;
        super::models::chain_object(slf.py(), chain).map(|c| c.into_any())
    }
}

/// The passivity controller equal to ``dob`` (section 4.4), sampled: ``K_v`` the DOB's velocity
/// gain ``Mbar (1 - e^(-dt/tau)) / dt`` (eq. 69's ``Mbar/tau`` as ``dt -> 0``), a forward-Euler
/// ``qd_r`` integrator, and the initial ``qd_r`` that makes
/// the two produce the same torques from the current state on.
///
/// Examples
/// --------
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
/// >>> dob = robots.DobTrackingController(
/// ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
/// ... )
/// >>> passivity = robots.equivalent_passivity(dob)
/// >>> a = robots.simulate(arm, dob, t_final=0.5, dt=1e-3)
/// >>> b = robots.simulate(arm, passivity, t_final=0.5, dt=1e-3)
/// >>> bool(np.abs(a["tau"] - b["tau"]).max() < 1e-12)
/// True
#[pyfunction]
pub(crate) fn equivalent_passivity(
    py: Python<'_>,
    dob: PyRef<'_, PyDobTracking>,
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

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyController>()?;
    m.add_function(wrap_pyfunction!(_controller_from_bytes, m)?)?;
    m.add_class::<PyDobTracking>()?;
    m.add_class::<PyPassivity>()?;
    m.add_class::<PyComputedTorque>()?;
    m.add_class::<PyPd>()?;
    m.add_class::<PyAdaptive>()?;
    m.add_function(wrap_pyfunction!(equivalent_passivity, m)?)?;
    Ok(())
}
