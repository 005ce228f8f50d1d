//! Bindings of the time-domain engine (`crate::sim`): conversion of the loop's blocks and the
//! simulation options, GIL released while Rust runs.

use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};

use super::convert::{real_vec, signal_mask};
use super::errors::{DimensionError, InvalidValueError};
use super::interrupt::interruptible;
use super::lti::system_tf;
use super::lti::PyStateSpace;
use super::lti::PyTransferFunction;
use super::qfilter::PyQFilter;
use super::uido::PyUido;
use crate::def::Dob;
use crate::py::errors::to_py;
use crate::sim::{
    self, Cogging, Friction, Hold, Integrator, LoopSystem, Nonlinear, Signal, SimSpec, OUTPUTS,
};

/// The realised loop of Fig. 2 (internal: use :class:`dobkit.Loop`).
///
/// Parameters
/// ----------
/// plant : system
///     The true plant P (continuous, proper).
/// dob : QFilter, Uido, (Q, nominal) or None
///     A designed Q (realised as ``Q P_n^-1`` and ``Q`` over ``F N_s``), a UIDO (its observer
///     state space, eqs. 41-47), or any proper Q with its nominal plant. A discrete Q runs as
///     designed, in the delta operator, and makes the loop sampled at its ``dt``.
/// controller : system or None
///     ``u_a = C (r - y_m)``; without it ``u_a = r`` (Fig. 1). Discrete when the DOB is.
#[pyclass(frozen, module = "dobkit._core", name = "LoopSystem")]
pub struct PyLoopSystem {
    pub(crate) inner: LoopSystem,
}

#[pymethods]
impl PyLoopSystem {
    #[new]
    #[pyo3(signature = (plant, dob = None, controller = None))]
    fn new(
        plant: &Bound<'_, PyAny>,
        dob: Option<&Bound<'_, PyAny>>,
        controller: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let p = system_tf(plant)?;
        let c = controller
            .filter(|c| !c.is_none())
            .map(system_tf)
            .transpose()?;
        let inner = match dob.filter(|d| !d.is_none()) {
            None => LoopSystem::new(&p, Dob::None, c.as_ref()).map_err(to_py)?,
            Some(d) => {
                if let Ok(q) = d.cast::<PyQFilter>() {
                    LoopSystem::new(&p, Dob::Def(q.get().inner()), c.as_ref()).map_err(to_py)?
                } else if let Ok(u) = d.cast::<PyUido>() {
                    LoopSystem::new(&p, Dob::Uido(&u.get().inner), c.as_ref()).map_err(to_py)?
                } else if let Ok((q, n)) = d.extract::<(Bound<'_, PyAny>, Bound<'_, PyAny>)>() {
                    let (q, n) = (system_tf(&q)?, system_tf(&n)?);
                    let dob = Dob::Filter { q: &q, nominal: &n };
                    LoopSystem::new(&p, dob, c.as_ref()).map_err(to_py)?
                } else {
                    return Err(PyTypeError::new_err(
                        "dob must be a QFilter, a Uido, a (Q, nominal) pair or None",
                    ));
                }
            }
        };
        Ok(Self { inner })
    }

    /// Number of states of the whole loop (plant, controller, DOB).
    #[getter]
    fn nstates(&self) -> usize {
        self.inner.n_states()
    }

    /// The LTI loop as one state space: inputs ``(r, d, xi)``, outputs
    /// ``(y, y_m, e, u_a, d_hat, u, u_p)``.
    fn closed_loop(&self) -> PyResult<PyStateSpace> {
        let names = |v: &[&str]| Some(v.iter().map(|s| s.to_string()).collect());
        PyStateSpace::labelled(
            self.inner.closed_loop().map_err(to_py)?,
            names(&["r", "d", "xi"]),
            names(&sim::OUTPUTS),
        )
    }

    /// Runs one simulation; returns a dict of the recorded signals (arrays on ``spec``'s ``t``).
    fn simulate<'py>(&self, py: Python<'py>, spec: &PySimSpec) -> PyResult<Bound<'py, PyDict>> {
        let substeps = match spec.inner.integrator {
            Some(Integrator::Rk4 { substeps }) => substeps,
            _ => 1,
        };
        let steps = spec.inner.grid.len.saturating_mul(substeps);
        let out = interruptible(py, steps, |stop| {
            self.inner.simulate_until(&spec.inner, stop)
        })?
        .map_err(to_py)?;
        let d = PyDict::new(py);
        for (name, (v, keep)) in OUTPUTS
            .iter()
            .zip(out.signals.into_iter().zip(spec.inner.record))
        {
            if keep {
                d.set_item(*name, PyArray1::from_vec(py, v))?;
            }
        }
        Ok(d)
    }
}

/// The inputs and options of one simulation (internal: built by :meth:`dobkit.Loop.simulate`).
#[pyclass(frozen, module = "dobkit._core", name = "SimSpec")]
pub struct PySimSpec {
    inner: SimSpec,
}

/// The uniform grid of a time array, read in place when it is contiguous float64.
fn times(t: &Bound<'_, PyAny>) -> PyResult<sim::Grid> {
    if let Ok(a) = t.extract::<numpy::PyReadonlyArray1<'_, f64>>() {
        if let Ok(s) = a.as_slice() {
            return sim::Grid::from_times(s).map_err(to_py);
        }
    }
    sim::Grid::from_times(&real_vec(t, "t")?).map_err(to_py)
}

/// A signal of `n` samples, or empty (zero) for None.
fn signal_or_zeros(obj: Option<&Bound<'_, PyAny>>, what: &str, n: usize) -> PyResult<Vec<f64>> {
    match obj.filter(|o| !o.is_none()) {
        None => Ok(Vec::new()),
        Some(o) => {
            let v = real_vec(o, what)?;
            if v.len() != n {
                return Err(DimensionError::new_err(format!(
                    "{what} has {} samples for {n} time points",
                    v.len()
                )));
            }
            Ok(v)
        }
    }
}

#[pymethods]
impl PySimSpec {
    #[new]
    #[pyo3(signature = (t, r = None, d = None, xi = None, *, friction = None, cogging = Vec::new(),
                        saturation = None, method = None, substeps = 1, hold = "zoh", dt = None,
                        discretization = "zoh", prewarp = None, x0 = None, record = None,
                        delay = 0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        t: &Bound<'_, PyAny>,
        r: Option<&Bound<'_, PyAny>>,
        d: Option<&Bound<'_, PyAny>>,
        xi: Option<&Bound<'_, PyAny>>,
        friction: Option<(f64, f64, Option<f64>)>,
        cogging: Vec<(f64, f64, f64)>,
        saturation: Option<f64>,
        method: Option<&str>,
        substeps: i64,
        hold: &str,
        dt: Option<f64>,
        discretization: &str,
        prewarp: Option<f64>,
        x0: Option<&Bound<'_, PyAny>>,
        record: Option<&Bound<'_, PyAny>>,
        delay: f64,
    ) -> PyResult<Self> {
        let grid = times(t)?;
        let substeps = usize::try_from(substeps).map_err(|_| {
            InvalidValueError::new_err(format!("substeps must be in 1..=1000000, got {substeps}"))
        })?;
        Integrator::Rk4 { substeps }.validate().map_err(to_py)?;
        let n = grid.len;
        let mut spec = SimSpec::new(grid);
        spec.r = signal_or_zeros(r, "r", n)?;
        spec.d = signal_or_zeros(d, "d", n)?;
        spec.xi = signal_or_zeros(xi, "xi", n)?;
        spec.nonlinear = nonlinear(friction, cogging, saturation);
        spec.nonlinear.validate().map_err(to_py)?;
        spec.integrator = match method {
            None => None,
            Some("exact") => Some(Integrator::Exact),
            Some("rk4") => Some(Integrator::Rk4 { substeps }),
            Some(other) => {
                return Err(InvalidValueError::new_err(format!(
                    "method must be 'exact' or 'rk4', got {other:?}"
                )))
            }
        };
        if method.is_none() && substeps != 1 {
            spec.integrator = Some(Integrator::Rk4 { substeps });
        }
        spec.hold = match hold {
            "zoh" => Hold::Zoh,
            "foh" => Hold::Foh,
            other => {
                return Err(InvalidValueError::new_err(format!(
                    "hold must be 'zoh' or 'foh', got {other:?}"
                )))
            }
        };
        let disc = super::convert::parse_method(discretization, prewarp, "discretization")?;
        spec.sampling = dt.map(|ts| (ts, disc));
        spec.delay = delay;
        if let Some(x0) = x0.filter(|o| !o.is_none()) {
            spec.y0 = real_vec(x0, "x0")?;
        }
        spec.record = signal_mask(record, &OUTPUTS, "record")?;
        Ok(Self { inner: spec })
    }

    /// Number of time points.
    fn __len__(&self) -> usize {
        self.inner.grid.len
    }
}

/// A time signal evaluated on ``t`` in Rust: ``spec`` is the tuple form of
/// :mod:`dobkit.signals` (``("step", amplitude, t0)``, ``("ramp", slope, t0)``,
/// ``("sine", amplitude, omega, phase)``, ``("chirp", amplitude, omega0, omega1, t1)``,
/// ``("noise", rms, bandwidth, seed, components)``, ``("sum", [(gain, spec), ...])``).
#[pyfunction]
pub(crate) fn sample_signal<'py>(
    py: Python<'py>,
    spec: &Bound<'py, PyAny>,
    t: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let sig = parse_signal(spec)?;
    let t = real_vec(t, "t")?;
    let v = py.detach(|| sig.sample(&t)).map_err(to_py)?;
    Ok(PyArray1::from_vec(py, v))
}

/// Validates a signal spec without sampling it (raised at construction, before any work).
#[pyfunction]
pub(crate) fn check_signal(spec: &Bound<'_, PyAny>) -> PyResult<()> {
    parse_signal(spec)?.validate().map_err(to_py)
}

/// Validates friction ``(coulomb, viscous, smoothing)``, cogging ``(amplitude, period, phase)``
/// and a saturation limit.
#[pyfunction]
#[pyo3(signature = (friction = None, cogging = None, saturation = None))]
pub(crate) fn check_nonlinear(
    friction: Option<(f64, f64, Option<f64>)>,
    cogging: Option<(f64, f64, f64)>,
    saturation: Option<f64>,
) -> PyResult<()> {
    let nl = nonlinear(friction, cogging.into_iter().collect(), saturation);
    nl.validate().map_err(to_py)
}

/// The plant-side elements from their tuple forms `(coulomb, viscous, smoothing)` and
/// `(amplitude, period, phase)`.
fn nonlinear(
    friction: Option<(f64, f64, Option<f64>)>,
    cogging: Vec<(f64, f64, f64)>,
    saturation: Option<f64>,
) -> Nonlinear {
    Nonlinear {
        friction: friction.map(|(coulomb, viscous, smoothing)| Friction {
            coulomb,
            viscous,
            smoothing,
        }),
        cogging: cogging
            .into_iter()
            .map(|(amplitude, period, phase)| Cogging {
                amplitude,
                period,
                phase,
            })
            .collect(),
        saturation,
    }
}

fn parse_signal(spec: &Bound<'_, PyAny>) -> PyResult<Signal> {
    let kind: String = spec
        .get_item(0)
        .and_then(|k| k.extract())
        .map_err(|_| PyTypeError::new_err("a signal spec is a tuple starting with its kind"))?;
    let f = |i: usize| -> PyResult<f64> { spec.get_item(i)?.extract() };
    Ok(match kind.as_str() {
        "step" => Signal::Step {
            amplitude: f(1)?,
            t0: f(2)?,
        },
        "ramp" => Signal::Ramp {
            slope: f(1)?,
            t0: f(2)?,
        },
        "sine" => Signal::Sine {
            amplitude: f(1)?,
            omega: f(2)?,
            phase: f(3)?,
        },
        "chirp" => Signal::Chirp {
            amplitude: f(1)?,
            omega0: f(2)?,
            omega1: f(3)?,
            t1: f(4)?,
        },
        "noise" => {
            let seed: i128 = spec.get_item(3)?.extract()?;
            let components: i64 = spec.get_item(4)?.extract()?;
            let seed = u64::try_from(seed).map_err(|_| {
                InvalidValueError::new_err(format!("noise seed must be in 0..2**64, got {seed}"))
            })?;
            let components = usize::try_from(components).map_err(|_| {
                InvalidValueError::new_err(format!(
                    "noise components must be in 1..=100000, got {components}"
                ))
            })?;
            Signal::Noise {
                rms: f(1)?,
                bandwidth: f(2)?,
                seed,
                components,
            }
        }
        "sum" => {
            let terms: Vec<(f64, Bound<'_, PyAny>)> = spec.get_item(1)?.extract()?;
            Signal::Sum(
                terms
                    .iter()
                    .map(|(g, s)| Ok((*g, parse_signal(s)?)))
                    .collect::<PyResult<_>>()?,
            )
        }
        other => {
            return Err(InvalidValueError::new_err(format!(
                "unknown signal kind {other:?}"
            )))
        }
    })
}

/// Runs many simulations in parallel (rayon, GIL released). ``systems`` and ``specs`` have the
/// same length; all specs the same number of time points. Returns a dict of 2-D arrays
/// ``(n_runs, len(t))`` for each recorded signal. Deterministic: each run is
/// sequential, so the numbers do not depend on ``threads``.
#[pyfunction]
#[pyo3(signature = (systems, specs, threads = None, on_error = "raise"))]
pub(crate) fn simulate_batch<'py>(
    py: Python<'py>,
    systems: Vec<PyRef<'py, PyLoopSystem>>,
    specs: Vec<PyRef<'py, PySimSpec>>,
    threads: Option<&Bound<'py, PyAny>>,
    on_error: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let on_error = super::convert::parse_on_error(on_error)?;
    let threads = threads.map(thread_count).transpose()?;
    if systems.len() != specs.len() || systems.is_empty() {
        return Err(DimensionError::new_err(format!(
            "simulate_batch: {} systems for {} input sets (need the same, at least one)",
            systems.len(),
            specs.len()
        )));
    }
    let n = specs[0].inner.grid.len;
    let record = specs[0].inner.record;
    if let Some(i) = specs
        .iter()
        .position(|s| s.inner.grid.len != n || s.inner.record != record)
    {
        return Err(DimensionError::new_err(format!(
            "simulate_batch: run {i} has {} time points or other recorded signals than run 0 ({n})",
            specs[i].inner.grid.len
        )));
    }
    let jobs: Vec<(&LoopSystem, &SimSpec)> = systems
        .iter()
        .zip(&specs)
        .map(|(l, s)| (&l.inner, &s.inner))
        .collect();
    let runs = interruptible(py, n.saturating_mul(jobs.len()), |stop| {
        sim::simulate_batch_until(&jobs, threads, stop)
    })?
    .map_err(to_py)?;
    let (outs, failures) = crate::exec::sort_failures(runs, on_error).map_err(to_py)?;
    let d = PyDict::new(py);
    for (j, name) in OUTPUTS.iter().enumerate() {
        if !record[j] {
            continue;
        }
        let mut flat = Vec::new();
        flat.try_reserve_exact(outs.len() * n).map_err(|_| {
            pyo3::exceptions::PyMemoryError::new_err(format!(
                "simulate_batch: not enough memory for {name} of {} runs x {n} samples ({:.1} MB)",
                outs.len(),
                (outs.len() * n * 8) as f64 / 1e6
            ))
        })?;
        for o in &outs {
            match o {
                Some(o) => flat.extend_from_slice(&o.signals[j]),
                None => flat.resize(flat.len() + n, f64::NAN), // a failed run (on_error="nan")
            }
        }
        let arr = PyArray1::from_vec(py, flat).reshape([outs.len(), n])?;
        let arr: Bound<'py, PyArray2<f64>> = arr;
        d.set_item(*name, arr)?;
    }
    d.set_item(
        "status",
        super::convert::run_status(py, outs.len(), failures)?,
    )?;
    Ok(d)
}

/// A thread count from Python, as a dobkit error when it is not a positive number.
pub(crate) fn thread_count(obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let n = super::convert::int_arg(obj, "threads")?;
    usize::try_from(n)
        .ok()
        .filter(|t| (1..=4096).contains(t))
        .ok_or_else(|| InvalidValueError::new_err(format!("threads must be in 1..=4096, got {n}")))
}

/// The PID controller ``kp + ki/s + kd s/(tf s + 1)`` as one proper transfer function.
///
/// Parameters
/// ----------
/// kp, ki, kd : float
///     Proportional, integral and derivative gains.
/// tau_f : float, optional
///     Time constant of the derivative filter (required when ``kd != 0``: a pure derivative is
///     improper).
///
/// Returns
/// -------
/// TransferFunction
///     With the factors ``s`` / ``(tau_f s + 1)`` cancelled exactly where a gain is zero.
///
/// Examples
/// --------
/// >>> C = dobkit.pid(kp=2.0, ki=1.0)
/// >>> C
/// TransferFunction([2.0, 1.0], [1.0, 0.0])
/// >>> dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3).is_proper()
/// True
#[pyfunction]
#[pyo3(signature = (kp, ki = 0.0, kd = 0.0, *, tau_f = None))]
pub(crate) fn pid(kp: f64, ki: f64, kd: f64, tau_f: Option<f64>) -> PyResult<PyTransferFunction> {
    Ok(PyTransferFunction::wrap(
        crate::pid::pid(kp, ki, kd, tau_f).map_err(to_py)?,
    ))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyLoopSystem>()?;
    m.add_class::<PySimSpec>()?;
    m.add_function(wrap_pyfunction!(sample_signal, m)?)?;
    m.add_function(wrap_pyfunction!(check_signal, m)?)?;
    m.add_function(wrap_pyfunction!(check_nonlinear, m)?)?;
    m.add_function(wrap_pyfunction!(simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(pid, m)?)?;
    // the recorded signals of a loop, named once (in the core)
    m.add("LOOP_SIGNALS", PyTuple::new(m.py(), sim::OUTPUTS)?)?;
    Ok(())
}
