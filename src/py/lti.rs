//! The two system classes, `dobkit.TransferFunction` and `dobkit.StateSpace` (their methods
//! are in `tf.rs` and `ss.rs`), and the one place where any system description a user hands
//! over becomes a core value: dobkit objects, python-control's SISO `TransferFunction` and
//! `StateSpace` (read only when the user has imported `control`; dobkit never imports it for
//! that), `(num, den)` pairs and real numbers.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyTuple};

use super::convert::{real_matrix, real_vec};
use super::errors::DimensionError;
use crate::poly::Poly;
use crate::ss::StateSpace;
use crate::tf::TransferFunction;

/// SISO transfer function ``num(s)/den(s)`` (continuous) or ``num(z)/den(z)`` (discrete).
///
/// Parameters
/// ----------
/// num, den : array_like
///     Coefficients in descending powers, as ``numpy.polyval`` and ``control.tf``.
/// dt : float or None, optional
///     Sampling time in seconds for a discrete-time system; ``None`` or ``0`` for continuous
///     time.
/// var : {"z", "delta"}, default "z"
///     Discrete time: the coefficients are in ``z``, or in the delta operator
///     ``delta = (z - 1)/dt``, the form that keeps a fast-sampled filter exact (discrete
///     :class:`QFilter` objects are held in it; docs/digital.md).
///
/// Notes
/// -----
/// Coefficients are stored as given; only exact leading zeros are removed, never small ones
/// (python-control strips coefficients below machine epsilon, which deletes the states of
/// ``(tau s)^4 / (tau s + 1)^4`` at ``tau = 1e-4``). Arithmetic never cancels factors on its own;
/// call :meth:`minreal` for that. The paper's filters, e.g. ``Q = 1/(tau s + 1)`` of Eq. (24),
/// are built with ordinary algebra on these objects.
///
/// Raises
/// ------
/// InvalidValueError
///     NaN/inf or complex coefficients, empty arrays, an all-zero denominator, ``dt < 0``.
/// DimensionError
///     2-D coefficient arrays.
/// TypeError
///     Inputs that are not numbers.
#[pyclass(frozen, subclass, module = "dobkit._core", name = "TransferFunction")]
#[derive(Clone)]
pub struct PyTransferFunction {
    pub(crate) inner: TransferFunction,
}

impl PyTransferFunction {
    pub(crate) fn wrap(inner: TransferFunction) -> Self {
        Self { inner }
    }
}

/// State-space system ``x' = A x + B u, y = C x + D u`` (discrete: ``x[k+1] = ...``).
///
/// Parameters
/// ----------
/// A, B, C, D : array_like
///     ``n x n``, ``n x m``, ``p x n``, ``p x m``. Scalars are 1x1, 1-D sequences one row (as
///     ``numpy.atleast_2d``).
/// dt : float or None, optional
///     Sampling time; ``None`` or ``0`` for continuous time.
///
/// Notes
/// -----
/// SISO first: ``to_tf``, ``zeros``, ``frequency_response`` and ``dcgain`` need one input and
/// one output. ``to_tf`` keeps all ``n`` states (python-control/slycot drop states of badly
/// scaled systems, docs/numerics.md): the characteristic polynomial comes from a balanced Hessenberg
/// form, the numerator from the determinant lemma, both time-scaled; the observer canonical
/// form of eqs. (34)-(38) and the controller form are read back exactly.
///
/// Raises
/// ------
/// DimensionError
///     Non-square ``A`` or mismatched ``B``, ``C``, ``D``.
/// InvalidValueError
///     NaN/inf entries, ``dt < 0``.
#[pyclass(frozen, module = "dobkit._core", name = "StateSpace")]
#[derive(Clone)]
pub struct PyStateSpace {
    pub(crate) inner: StateSpace,
}

impl PyStateSpace {
    pub(crate) fn wrap(inner: StateSpace) -> Self {
        Self { inner }
    }
}

/// A system argument as a core value: state space stays state space.
pub(crate) enum System {
    Tf(TransferFunction),
    Ss(StateSpace),
}

/// `control.<name>` when the user has imported python-control (`None` otherwise: then no
/// object can be one of its systems).
fn control_class<'py>(py: Python<'py>, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    let modules = py.import("sys")?.getattr("modules")?;
    match modules.cast::<PyDict>()?.get_item("control")? {
        Some(ct) => Ok(Some(ct.getattr(name)?)),
        None => Ok(None),
    }
}

fn is_control<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<bool> {
    match control_class(obj.py(), name)? {
        Some(cls) => obj.is_instance(&cls),
        None => Ok(false),
    }
}

/// python-control's timebase: `0` is continuous; `None`/`True` (unspecified) are refused.
fn control_dt(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    let dt = obj.getattr("dt")?;
    // True (any sampling time) or None is unspecified; False == 0 is continuous
    let unspecified = dt.is_none() || (dt.is_instance_of::<PyBool>() && dt.extract::<bool>()?);
    if unspecified {
        return Err(PyTypeError::new_err(
            "python-control system with unspecified sampling time (dt=True or None); give dobkit the sampling time in seconds",
        ));
    }
    let dt: f64 = dt.extract()?;
    Ok((dt != 0.0).then_some(dt))
}

fn require_siso(obj: &Bound<'_, PyAny>) -> PyResult<()> {
    let (ni, no): (usize, usize) = (
        obj.getattr("ninputs")?.extract()?,
        obj.getattr("noutputs")?.extract()?,
    );
    if ni != 1 || no != 1 {
        return Err(DimensionError::new_err(format!(
            "SISO only: got a python-control system with {no} outputs and {ni} inputs"
        )));
    }
    Ok(())
}

/// A SISO `control.TransferFunction` (`None` for other objects).
fn from_control_tf(obj: &Bound<'_, PyAny>) -> PyResult<Option<TransferFunction>> {
    if !is_control(obj, "TransferFunction")? {
        return Ok(None);
    }
    require_siso(obj)?;
    let num = obj.getattr("num")?.get_item(0)?.get_item(0)?;
    let den = obj.getattr("den")?.get_item(0)?.get_item(0)?;
    Ok(Some(tf_from_coeffs(&num, &den, control_dt(obj)?)?))
}

/// A `control.StateSpace` (`None` for other objects).
fn from_control_ss(obj: &Bound<'_, PyAny>) -> PyResult<Option<StateSpace>> {
    if !is_control(obj, "StateSpace")? {
        return Ok(None);
    }
    let m = |name: &str| real_matrix(&obj.getattr(name)?, name);
    Ok(Some(StateSpace::new(
        m("A")?,
        m("B")?,
        m("C")?,
        m("D")?,
        control_dt(obj)?,
    )?))
}

/// Descending coefficient arrays as a transfer function (what `TransferFunction(num, den,
/// dt)` does).
pub(crate) fn tf_from_coeffs(
    num: &Bound<'_, PyAny>,
    den: &Bound<'_, PyAny>,
    dt: Option<f64>,
) -> PyResult<TransferFunction> {
    tf_from_coeffs_in(num, den, dt, "z")
}

/// As [`tf_from_coeffs`], with discrete coefficients in `var` (`"z"` or `"delta"`).
pub(crate) fn tf_from_coeffs_in(
    num: &Bound<'_, PyAny>,
    den: &Bound<'_, PyAny>,
    dt: Option<f64>,
    var: &str,
) -> PyResult<TransferFunction> {
    let n = Poly::from_descending(&real_vec(num, "numerator")?)?;
    let d = Poly::from_descending(&real_vec(den, "denominator")?)?;
    if d.is_zero() {
        return Err(super::errors::InvalidValueError::new_err(
            "denominator: all coefficients are zero",
        ));
    }
    match (var, dt) {
        ("z", _) | ("s", None) => Ok(TransferFunction::new(n, d, dt)?),
        ("delta", Some(t)) => Ok(TransferFunction::new_delta(n, d, t)?),
        ("delta", None) => Err(super::errors::TimebaseError::new_err(
            "var='delta' is the delta operator (z - 1)/dt of a discrete system: give dt",
        )),
        (other, _) => Err(super::errors::InvalidValueError::new_err(format!(
            "var must be 'z' or 'delta', got {other:?}"
        ))),
    }
}

/// A real number that is not a bool (Python's and numpy's ints and floats), as a gain.
fn real_number(obj: &Bound<'_, PyAny>) -> PyResult<Option<f64>> {
    if obj.is_instance_of::<PyBool>() {
        return Ok(None);
    }
    let real = obj.py().import("numbers")?.getattr("Real")?;
    if !obj.is_instance(&real)? {
        return Ok(None);
    }
    Ok(Some(obj.extract()?))
}

/// The static gain `k` as `TransferFunction([k], [1], dt)` builds it (a non-finite gain is a
/// non-finite numerator).
fn gain_tf(py: Python<'_>, k: f64, dt: Option<f64>) -> PyResult<TransferFunction> {
    let num = pyo3::types::PyList::new(py, [k])?;
    let den = pyo3::types::PyList::new(py, [1.0])?;
    tf_from_coeffs(num.as_any(), den.as_any(), dt)
}

/// The right-hand operand of `TransferFunction` arithmetic beyond `TransferFunction`, `int`
/// and `float`: numpy reals and python-control transfer functions; `None` for anything else
/// (the operator returns `NotImplemented`).
pub(crate) fn operand(
    obj: &Bound<'_, PyAny>,
    dt: Option<f64>,
) -> PyResult<Option<TransferFunction>> {
    if let Some(k) = real_number(obj)? {
        return Ok(Some(gain_tf(obj.py(), k, dt)?));
    }
    from_control_tf(obj)
}

/// Any system description as a core value; `dt` is the timebase of pairs and numbers (and
/// is read only for them).
pub(crate) fn system(obj: &Bound<'_, PyAny>, dt: Option<&Bound<'_, PyAny>>) -> PyResult<System> {
    if let Ok(g) = obj.cast::<PyTransferFunction>() {
        return Ok(System::Tf(g.get().inner.clone()));
    }
    if let Ok(s) = obj.cast::<PyStateSpace>() {
        return Ok(System::Ss(s.get().inner.clone()));
    }
    if let Some(s) = from_control_ss(obj)? {
        return Ok(System::Ss(s));
    }
    if let Some(g) = from_control_tf(obj)? {
        return Ok(System::Tf(g));
    }
    if let Ok(pair) = obj.cast::<PyTuple>() {
        if pair.len() == 2 {
            return Ok(System::Tf(tf_from_coeffs(
                &pair.get_item(0)?,
                &pair.get_item(1)?,
                super::convert::sampling_time(dt)?,
            )?));
        }
    }
    if let Some(k) = real_number(obj)? {
        let dt = super::convert::sampling_time(dt)?;
        return Ok(System::Tf(gain_tf(obj.py(), k, dt)?));
    }
    Err(PyTypeError::new_err(format!(
        "expected a dobkit.TransferFunction, a SISO control.TransferFunction, a (num, den) pair or a real number, got {}",
        obj.get_type().name()?
    )))
}

/// An optional system argument (absent or None: no block) as a transfer function.
pub(crate) fn optional_tf(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<TransferFunction>> {
    obj.filter(|o| !o.is_none()).map(system_tf).transpose()
}

/// Any SISO system description as a transfer function (state space through the
/// order-preserving `StateSpace.to_tf`, never slycot's).
pub(crate) fn system_tf(obj: &Bound<'_, PyAny>) -> PyResult<TransferFunction> {
    system_tf_dt(obj, None)
}

fn system_tf_dt(
    obj: &Bound<'_, PyAny>,
    dt: Option<&Bound<'_, PyAny>>,
) -> PyResult<TransferFunction> {
    if let Some(s) = from_control_ss(obj)? {
        // the MIMO check names the python-control system
        require_siso(obj)?;
        return Ok(s.to_tf()?);
    }
    match system(obj, dt)? {
        System::Tf(g) => Ok(g),
        System::Ss(s) => Ok(s.to_tf()?),
    }
}

/// The python-control system with the same coefficients (matrices) and timebase (imports
/// `control`).
pub(crate) fn to_control<'py>(py: Python<'py>, sys: &System) -> PyResult<Bound<'py, PyAny>> {
    let ct = py.import("control")?;
    let kw = PyDict::new(py);
    match sys {
        System::Tf(g) => {
            kw.set_item("dt", g.dt().unwrap_or(0.0))?;
            let g = g.to_z()?; // python-control holds z coefficients
            ct.call_method(
                "tf",
                (g.num().to_descending(), g.den().to_descending()),
                Some(&kw),
            )
        }
        System::Ss(s) => {
            kw.set_item("dt", s.dt().unwrap_or(0.0))?;
            let m = |m: &nalgebra::DMatrix<f64>| super::convert::to_numpy(py, m);
            ct.call_method(
                "ss",
                (m(s.a())?, m(s.b())?, m(s.c())?, m(s.d())?),
                Some(&kw),
            )
        }
    }
}

/// Coerces a system description to a :class:`dobkit.TransferFunction`.
///
/// Parameters
/// ----------
/// sys : TransferFunction, StateSpace, control.TransferFunction, control.StateSpace, (num, den) or real number
///     A dobkit transfer function is returned as is. A SISO python-control transfer function
///     is converted with its coefficients and timebase; state-space systems through
///     dobkit's order-preserving ``StateSpace.to_tf``. A ``(num, den)`` pair holds
///     descending coefficients. A real number is a static gain.
/// dt : float or None, optional
///     Timebase for ``(num, den)`` pairs and gains.
///
/// Returns
/// -------
/// TransferFunction
///
/// Raises
/// ------
/// DimensionError
///     For MIMO systems ("SISO only").
/// TypeError
///     For anything else.
#[pyfunction]
#[pyo3(signature = (sys, dt = None))]
pub(crate) fn as_tf<'py>(
    sys: &Bound<'py, PyAny>,
    dt: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    if sys.cast::<PyTransferFunction>().is_ok() {
        return Ok(sys.clone());
    }
    let g = system_tf_dt(sys, dt)?;
    Ok(Py::new(sys.py(), PyTransferFunction::wrap(g))?
        .into_bound(sys.py())
        .into_any())
}

/// Like :func:`as_tf`, but state-space inputs (dobkit or python-control) stay state space.
///
/// Returns
/// -------
/// StateSpace or TransferFunction
#[pyfunction]
#[pyo3(signature = (sys, dt = None))]
pub(crate) fn as_system<'py>(
    sys: &Bound<'py, PyAny>,
    dt: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    if sys.cast::<PyTransferFunction>().is_ok() || sys.cast::<PyStateSpace>().is_ok() {
        return Ok(sys.clone());
    }
    let py = sys.py();
    Ok(match system(sys, dt)? {
        System::Tf(g) => Py::new(py, PyTransferFunction::wrap(g))?
            .into_bound(py)
            .into_any(),
        System::Ss(s) => Py::new(py, PyStateSpace::wrap(s))?
            .into_bound(py)
            .into_any(),
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTransferFunction>()?;
    m.add_class::<PyStateSpace>()?;
    m.add_function(wrap_pyfunction!(as_tf, m)?)?;
    m.add_function(wrap_pyfunction!(as_system, m)?)?;
    Ok(())
}
