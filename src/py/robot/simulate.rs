//! Closed-loop robot runs in Rust: `simulate` and the parallel `simulate_robots`.

use numpy::{PyArray1, PyArray3, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::controllers::{controller_object, PyController};
use super::models::robot;
use super::per_joint;
use super::trajectory::PyTrajectory;
use crate::py::convert::{run_status, signal_mask};
use crate::py::errors::to_py;
use crate::py::errors::{DimensionError, InvalidValueError};
use crate::py::interrupt::interruptible;
use crate::robot::control::Controller;
use crate::robot::run::{self, Disturbance, Integrator, RunSpec, TrackingRun};
use crate::robot::{Robot, Trajectory};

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

/// The keyword arguments a run shares with every other run of `simulate(_robots)`.
struct RunOptions<'a, 'py> {
    t_final: f64,
    q0: Option<&'a Bound<'py, PyAny>>,
    qd0: Option<&'a Bound<'py, PyAny>>,
    constant: Option<&'a Bound<'py, PyAny>>,
    coulomb: Option<&'a Bound<'py, PyAny>>,
    viscous: Option<&'a Bound<'py, PyAny>>,
    integrator: &'a str,
    torque_limit: Option<&'a Bound<'py, PyAny>>,
    record: [bool; 5],
    control: &'a str,
}

/// The options of a run of `n` joints whose default start is `start`'s.
fn run_spec(n: usize, start: &Trajectory, o: &RunOptions<'_, '_>) -> PyResult<RunSpec> {
    let RunOptions {
        t_final,
        q0,
        qd0,
        constant,
        coulomb,
        viscous,
        integrator,
        torque_limit,
        record,
        control,
    } = *o;
    let continuous = match control {
        "sampled" => false,
        "continuous" => true,
        other => {
            return Err(InvalidValueError::new_err(format!(
                "control must be 'sampled' or 'continuous', got {other:?}"
            )))
        }
    };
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
        continuous,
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
/// control : {"sampled", "continuous"}
///     ``"sampled"`` (default): the controller runs every ``dt``, its torque held over the
///     step, as on a drive. ``"continuous"``: the controller unsampled, as in the paper's
///     analysis: its state (DOB ``x_f`` with ``x_f' = (Mbar/tau) u_a``, ``qd_r``, an adaptive
///     ``theta_hat``, the filters of eq. 73) is integrated with the robot's by RK4 and the
///     torque is evaluated at every stage (the controller's own ``dt`` does not enter; no
///     ``torque_limit``). The sampled runs converge to it at O(dt).
///
/// Returns
/// -------
/// dobkit.robots.RobotResult
///     ``t`` (N,), ``q``, ``qd``, ``tau``, ``e = q - q_d``, ``d_hat`` as ``(n_joints, N)``
///     (those of ``signals``). The extension's own function returns them as a dict, which
///     :func:`dobkit.robots.simulate` wraps.
///     ``d_hat`` has Fig. 2's sign (the DOB's plant sees ``u + d_in``): a load ``d`` of eq.
///     (63) is estimated as ``-d``. ``controller`` is a copy of the controller as the run left
///     it (an adaptive controller's ``theta_hat``, a DOB's filter state); the controller given
///     is not changed.
///
/// Examples
/// --------
/// >>> from dobkit import robots
/// >>> arm = robots.TwoLinkArm(m=(1.0, 1.0), l=(0.5, 0.5), lc=(0.25, 0.25), inertia=(0.02, 0.02))
/// >>> traj = robots.Trajectory.sinusoid(c=[0.0, 0.0], a=[0.2, 0.1], w=[2.0, 3.0])
/// >>> dob = robots.DobTrackingController(
/// ...     mbar=[0.1, 0.05], tau=0.01, zeta=1.0, lam=20.0, trajectory=traj, dt=1e-3
/// ... )
/// >>> run = robots.simulate(arm, dob, t_final=0.5, dt=1e-3, coulomb=[0.5, 0.2])
/// >>> sorted(run)
/// ['d_hat', 'e', 'q', 'qd', 't', 'tau']
/// >>> run["q"].shape, run["t"][:2]
/// ((2, 500), array([0.   , 0.001]))
#[pyfunction]
// A keyword API: each option is one Python argument (an options struct would be a dict).
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (robot, controller, trajectory = None, *, t_final, dt, q0 = None, qd0 = None,
                    constant = None, coulomb = None, viscous = None, integrator = "rk4",
                    torque_limit = None, signals = None, control = "sampled"))]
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
    control: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let record = signal_mask(signals, &run::SIGNALS, "signals")?;
    let r = self::robot(robot)?;
    let traj = trajectory.map_or_else(|| controller.traj.clone(), |t| t.inner.clone());
    let n = r.n_joints();
    let options = RunOptions {
        t_final,
        q0,
        qd0,
        constant,
        coulomb,
        viscous,
        integrator,
        torque_limit,
        record,
        control,
    };
    let spec = run_spec(n, &traj, &options)?;
    let (ctl, ctl_traj) = (controller.inner.clone(), controller.traj.clone());
    // The run works on a copy: release the borrow, so that another thread may reset or step
    // the controller meanwhile (it used to raise "Already borrowed").
    drop(controller);
    let steps = run_steps(t_final, dt);
    let (run, last) = interruptible(py, steps, |stop| {
        run::run_final(&r, &ctl, &traj, dt, &spec, stop)
    })?
    .map_err(to_py)?;
    let d = run_dict(py, run, record, false)?;
    d.set_item("controller", controller_object(py, last, ctl_traj)?)?;
    Ok(d)
}

/// Many closed-loop runs in parallel in Rust (rayon, GIL released): one per
/// ``(robot, controller)`` pair, the same options for all. Returns the arrays of
/// :func:`simulate` stacked as ``(n_runs, n_joints, N)``; the numbers do not depend on
/// ``threads``. ``out``, a dict of C-contiguous float64 ``(n_runs, n_joints, N)`` arrays
/// (one per recorded signal, e.g. the result of an earlier batch), is written in place and
/// returned: reused memory needs no fresh pages. ``on_error="nan"`` keeps the other runs when
/// one fails: its arrays are NaN and ``status[i]`` names its error (``"ok"`` otherwise).
#[pyfunction]
// A keyword API: each option is one Python argument (an options struct would be a dict).
#[allow(clippy::too_many_arguments)]
#[pyo3(name = "simulate_robots", signature = (robots, controllers, *, t_final, dt, q0 = None, qd0 = None, constant = None,
                    coulomb = None, viscous = None, integrator = "rk4", torque_limit = None,
                    signals = None, threads = None, out = None, on_error = "raise",
                    control = "sampled"))]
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
    on_error: &str,
    control: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let on_error = crate::py::convert::parse_on_error(on_error)?;
    let record = signal_mask(signals, &run::SIGNALS, "signals")?;
    let threads = threads.map(crate::py::sim::thread_count).transpose()?;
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
    let options = RunOptions {
        t_final,
        q0,
        qd0,
        constant,
        coulomb,
        viscous,
        integrator,
        torque_limit,
        record,
        control,
    };
    let specs = controllers
        .iter()
        .map(|c| run_spec(n, &c.traj, &options))
        .collect::<PyResult<Vec<_>>>()?;
    let ctls: Vec<(Controller, Trajectory)> = controllers
        .iter()
        .map(|c| (c.inner.clone(), c.traj.clone()))
        .collect();
    drop(controllers); // the runs work on copies: no borrow held while the GIL is released
    let steps = run_steps(t_final, dt).saturating_mul(rs.len());
    let Some(out) = out else {
        let (runs, failures) = interruptible(py, steps, |stop| {
            run::run_batch(&batch_jobs(&rs, &ctls, &specs, dt), threads, stop, on_error)
        })?
        .map_err(to_py)?;
        let d = run_dict(py, runs, record, true)?;
        d.set_item("status", run_status(py, rs.len(), failures)?)?;
        return Ok(d);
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
    let (t, failures) = interruptible(py, steps, |stop| {
        run::run_batch_into(
            &batch_jobs(&rs, &ctls, &specs, dt),
            threads,
            fields,
            stop,
            on_error,
        )
    })?
    .map_err(to_py)?;
    drop(views);
    let d = PyDict::new(py);
    d.set_item("t", PyArray1::from_vec(py, t))?;
    d.set_item("status", run_status(py, rs.len(), failures)?)?;
    for (name, a) in arrays {
        d.set_item(name, a)?;
    }
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add(
        "ROBOT_SIGNALS",
        pyo3::types::PyTuple::new(m.py(), run::SIGNALS)?,
    )?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_robots, m)?)?;
    Ok(())
}
