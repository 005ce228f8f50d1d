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
use crate::py::errors::to_py;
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
///
/// Examples
/// --------
/// >>> G = dobkit.tf([1], [0.01, 1])  # Q = 1/(tau s + 1), tau = 10 ms (eq. 24)
/// >>> G
/// TransferFunction([1.0], [0.01, 1.0])
/// >>> G.poles(), G.dcgain()
/// (array([-100.+0.j]), 1.0)
/// >>> float(abs(G.frequency_response([100.0])[0]))  # -3 dB at 1/tau
/// 0.7071067811865476
/// >>> s = dobkit.tf("s")
/// >>> (1 / (0.01 * s + 1)).allclose(G)
/// True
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
/// inputs, outputs : str or sequence of str, optional
///     Names of the inputs and outputs (python-control's ``inputs=``/``outputs=``), kept
///     for :meth:`to_control`; by default python-control's ``u[i]``, ``y[i]``. :func:`c2d`
///     and the conversion of a python-control state space keep them; operations that make
///     a new system (a similarity transform, ``to_tf``) drop them.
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
///
/// Examples
/// --------
/// >>> S = dobkit.ss([[-1.0]], [[1.0]], [[2.0]], [[0.0]])
/// >>> S.to_tf()
/// TransferFunction([2.0], [1.0, 1.0])
/// >>> S.A.shape, S.is_stable()
/// ((1, 1), True)
#[pyclass(frozen, module = "dobkit._core", name = "StateSpace")]
#[derive(Clone)]
pub struct PyStateSpace {
    pub(crate) inner: StateSpace,
    /// The signals' names, for python-control (`to_control`): Python-side data only, kept by
    /// `c2d` and dropped by the other operations. `None`: python-control's `u[i]`, `y[i]`.
    pub(crate) inputs: Option<Vec<String>>,
    pub(crate) outputs: Option<Vec<String>>,
}

impl PyStateSpace {
    pub(crate) fn wrap(inner: StateSpace) -> Self {
        Self {
            inner,
            inputs: None,
            outputs: None,
        }
    }

    /// The system with names for its inputs and outputs (one per column of `B`, row of `C`).
    pub(crate) fn labelled(
        inner: StateSpace,
        inputs: Option<Vec<String>>,
        outputs: Option<Vec<String>>,
    ) -> PyResult<Self> {
        let check = |names: &Option<Vec<String>>, n: usize, what: &str| match names {
            Some(v) if v.len() != n => Err(DimensionError::new_err(format!(
                "{what}: {} names for {n} {what}",
                v.len()
            ))),
            _ => Ok(()),
        };
        check(&inputs, inner.b().ncols(), "inputs")?;
        check(&outputs, inner.c().nrows(), "outputs")?;
        Ok(Self {
            inner,
            inputs,
            outputs,
        })
    }
}

/// Signal names given as one string or a sequence of strings (python-control's forms).
pub(crate) fn signal_names(
    obj: Option<&Bound<'_, PyAny>>,
    what: &str,
) -> PyResult<Option<Vec<String>>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if let Ok(one) = obj.extract::<String>() {
        return Ok(Some(vec![one]));
    }
    obj.extract::<Vec<String>>().map(Some).map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected a string or a sequence of strings, got {}",
            obj.get_type()
                .name()
                .map_or_else(|_| "?".to_string(), |n| n.to_string())
        ))
    })
}

/// Names for python-control's `tf`/`ss` keywords (`None`: python-control's default).
#[derive(Default)]
pub(crate) struct ControlNames {
    pub(crate) inputs: Option<Vec<String>>,
    pub(crate) outputs: Option<Vec<String>>,
    pub(crate) states: Option<Vec<String>>,
    pub(crate) name: Option<String>,
}

/// The attributes python-control's functions read from their systems: a dobkit system
/// meets them when passed to those functions, and its AttributeError then says what to do.
const CONTROL_ATTRIBUTES: &[&str] = &[
    "isctime",
    "isdtime",
    "issiso",
    "input_labels",
    "output_labels",
    "state_labels",
    "input_index",
    "output_index",
    "state_index",
    "update_names",
    "plot_phase",
    "plot_magnitude",
    "plot_type",
    "sysname",
    "name",
    "magnitude",
    "phase",
    "omega",
    "fresp",
    "response",
    "ntraces",
    "params",
    "nlsys",
    "_isstatic",
    "_generic_name_check",
    "_rhs",
    "_out",
];

/// The AttributeError of a missing attribute `name` on a dobkit system (`kind` its class).
pub(crate) fn missing_attribute(kind: &str, name: &str) -> PyErr {
    if CONTROL_ATTRIBUTES.contains(&name) {
        pyo3::exceptions::PyAttributeError::new_err(format!(
            "'{kind}' object has no attribute '{name}': a dobkit {kind} is not a python-control \
             system; pass sys.to_control() to python-control's functions"
        ))
    } else {
        pyo3::exceptions::PyAttributeError::new_err(format!(
            "'{kind}' object has no attribute '{name}'"
        ))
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
    Ok(Some(
        StateSpace::new(m("A")?, m("B")?, m("C")?, m("D")?, control_dt(obj)?).map_err(to_py)?,
    ))
}

/// `scipy.signal.<name>` when the user has imported scipy.signal (`None` otherwise: then no
/// object can be one of its systems).
fn scipy_class<'py>(py: Python<'py>, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
    let modules = py.import("sys")?.getattr("modules")?;
    match modules.cast::<PyDict>()?.get_item("scipy.signal")? {
        Some(sig) => Ok(Some(sig.getattr(name)?)),
        None => Ok(None),
    }
}

fn is_scipy(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<bool> {
    match scipy_class(obj.py(), name)? {
        Some(cls) => obj.is_instance(&cls),
        None => Ok(false),
    }
}

/// A `scipy.signal` LTI system (`lti`/`dlti`: `TransferFunction`, `ZerosPolesGain` or
/// `StateSpace`); `None` for other objects. scipy's `dt=True` (discrete, period unspecified)
/// is refused, as python-control's.
fn from_scipy(obj: &Bound<'_, PyAny>) -> PyResult<Option<System>> {
    let dt = if is_scipy(obj, "dlti")? {
        let dt = obj.getattr("dt")?;
        if dt.is_instance_of::<PyBool>() {
            return Err(PyTypeError::new_err(
                "scipy.signal system with unspecified sampling time (dt=True); give dobkit the sampling time in seconds",
            ));
        }
        Some(dt.extract::<f64>()?)
    } else if is_scipy(obj, "lti")? {
        None
    } else {
        return Ok(None);
    };
    if is_scipy(obj, "StateSpace")? {
        let m = |name: &str| real_matrix(&obj.getattr(name)?, name);
        let s = StateSpace::new(m("A")?, m("B")?, m("C")?, m("D")?, dt).map_err(to_py)?;
        return Ok(Some(System::Ss(s)));
    }
    if is_scipy(obj, "ZerosPolesGain")? {
        let roots = |name: &str| -> PyResult<Poly> {
            let r: Vec<num_complex::Complex64> = obj
                .py()
                .import("numpy")?
                .call_method1("asarray", (obj.getattr(name)?, "complex128"))?
                .call_method0("tolist")?
                .extract()?;
            Poly::from_roots(&r).map_err(to_py)
        };
        let gain: f64 = obj.getattr("gain")?.call_method0("__float__")?.extract()?;
        let g = TransferFunction::new(
            roots("zeros")?.scale(gain).map_err(to_py)?,
            roots("poles")?,
            dt,
        )
        .map_err(to_py)?;
        return Ok(Some(System::Tf(g)));
    }
    // TransferFunction: SISO coefficients are 1-D (scipy squeezes a single row)
    let num = obj.getattr("num")?;
    if num.getattr("ndim")?.extract::<usize>()? != 1 {
        return Err(DimensionError::new_err(format!(
            "SISO only: got a scipy.signal transfer function with numerator shape {}",
            num.getattr("shape")?.str()?
        )));
    }
    let g = tf_from_coeffs(&num, &obj.getattr("den")?, dt)?;
    Ok(Some(System::Tf(g)))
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
    let n = Poly::from_descending(&real_vec(num, "numerator")?).map_err(to_py)?;
    let d = Poly::from_descending(&real_vec(den, "denominator")?).map_err(to_py)?;
    if d.is_zero() {
        return Err(super::errors::InvalidValueError::new_err(
            "denominator: all coefficients are zero",
        ));
    }
    match (var, dt) {
        ("z", _) | ("s", None) => Ok(TransferFunction::new(n, d, dt).map_err(to_py)?),
        ("delta", Some(t)) => Ok(TransferFunction::new_delta(n, d, t).map_err(to_py)?),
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
/// and `float`: numpy reals, python-control transfer functions and scipy.signal systems;
/// `None` for anything else (the operator returns `NotImplemented`).
pub(crate) fn operand(
    obj: &Bound<'_, PyAny>,
    dt: Option<f64>,
) -> PyResult<Option<TransferFunction>> {
    if let Some(k) = real_number(obj)? {
        return Ok(Some(gain_tf(obj.py(), k, dt)?));
    }
    if let Some(g) = from_control_tf(obj)? {
        return Ok(Some(g));
    }
    // scipy.signal systems, as anywhere else a system is taken (a SISO state space by its
    // order-preserving transfer function)
    match from_scipy(obj)? {
        Some(System::Tf(g)) => Ok(Some(g)),
        Some(System::Ss(s)) => Ok(Some(s.to_tf().map_err(to_py)?)),
        None => Ok(None),
    }
}

/// `(num, den)` or `[num, den]`: two coefficient sequences or numbers (a list of two numbers
/// is the coefficients of one polynomial, not a pair).
fn coefficient_pair<'py>(
    obj: &Bound<'py, PyAny>,
) -> PyResult<Option<(Bound<'py, PyAny>, Bound<'py, PyAny>)>> {
    let items = if let Ok(t) = obj.cast::<PyTuple>() {
        (t.len() == 2).then(|| (t.get_item(0), t.get_item(1)))
    } else if let Ok(l) = obj.cast::<pyo3::types::PyList>() {
        (l.len() == 2).then(|| (l.get_item(0), l.get_item(1)))
    } else {
        None
    };
    let Some((num, den)) = items else {
        return Ok(None);
    };
    let (num, den) = (num?, den?);
    if obj.is_instance_of::<pyo3::types::PyList>()
        && real_number(&num)?.is_some()
        && real_number(&den)?.is_some()
    {
        return Ok(None);
    }
    Ok(Some((num, den)))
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
    if let Some(sys) = from_scipy(obj)? {
        return Ok(sys);
    }
    if let Some((num, den)) = coefficient_pair(obj)? {
        let dt = super::convert::sampling_time(dt)?;
        return Ok(System::Tf(tf_from_coeffs(&num, &den, dt)?));
    }
    if let Some(k) = real_number(obj)? {
        let dt = super::convert::sampling_time(dt)?;
        return Ok(System::Tf(gain_tf(obj.py(), k, dt)?));
    }
    if is_control(obj, "FrequencyResponseData")? {
        return Err(PyTypeError::new_err(
            "a control.FrequencyResponseData is measured data, not a transfer function: \
             dobkit.frd_loop, frd_analysis, nyquist_stability, frd_margins and margins take it",
        ));
    }
    Err(PyTypeError::new_err(format!(
        "expected a dobkit or python-control system (TransferFunction, StateSpace), a \
         scipy.signal lti/dlti, a (num, den) pair or a real number, got {}",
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
        return s.to_tf().map_err(to_py);
    }
    match system(obj, dt)? {
        System::Tf(g) => Ok(g),
        System::Ss(s) => Ok(s.to_tf().map_err(to_py)?),
    }
}

/// The python-control system with the same coefficients (matrices) and timebase (imports
/// `control`).
pub(crate) fn to_control<'py>(
    py: Python<'py>,
    sys: &System,
    names: ControlNames,
) -> PyResult<Bound<'py, PyAny>> {
    let ct = py.import("control")?;
    let kw = PyDict::new(py);
    for (key, value) in [
        ("inputs", names.inputs),
        ("outputs", names.outputs),
        ("states", names.states),
    ] {
        if let Some(v) = value {
            kw.set_item(key, v)?;
        }
    }
    if let Some(name) = names.name {
        kw.set_item("name", name)?;
    }
    match sys {
        System::Tf(g) => {
            kw.set_item("dt", g.dt().unwrap_or(0.0))?;
            let g = g.to_z().map_err(to_py)?; // python-control holds z coefficients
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
///
/// Examples
/// --------
/// >>> dobkit.as_tf(([1], [1, 1]))
/// TransferFunction([1.0], [1.0, 1.0])
/// >>> dobkit.as_tf(2.5)
/// TransferFunction([2.5], [1.0])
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
///
/// Examples
/// --------
/// >>> dobkit.as_system(dobkit.ss(-1.0, 1.0, 1.0, 0.0))
/// StateSpace([[-1.0]], [[1.0]], [[1.0]], [[0.0]])
/// >>> dobkit.as_system(([1], [1, 1]))
/// TransferFunction([1.0], [1.0, 1.0])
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
        System::Ss(s) => {
            // a python-control state space brings its signal names along
            let names = |attr: &str| -> PyResult<Option<Vec<String>>> {
                if !is_control(sys, "StateSpace")? {
                    return Ok(None);
                }
                Ok(Some(sys.getattr(attr)?.extract()?))
            };
            let (inputs, outputs) = (names("input_labels")?, names("output_labels")?);
            Py::new(py, PyStateSpace::labelled(s, inputs, outputs)?)?
                .into_bound(py)
                .into_any()
        }
    })
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTransferFunction>()?;
    m.add_class::<PyStateSpace>()?;
    m.add_function(wrap_pyfunction!(as_tf, m)?)?;
    m.add_function(wrap_pyfunction!(as_system, m)?)?;
    Ok(())
}
