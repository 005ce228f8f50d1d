//! Conversion of Python inputs to core values: coefficient arrays, sampling times, points.
//!
//! Every rejection here names the argument and the offending value, and is either a dobkit
//! error or a `TypeError`; nothing in this module may panic.

use num_complex::Complex64;
use numpy::{PyArrayDescrMethods, PyReadonlyArrayDyn, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyFloat, PyInt};

use super::errors::{DimensionError, InvalidValueError};
use crate::error::check_finite;
use crate::py::errors::to_py;

/// An integer argument (a Python or numpy int, not a bool) as `i64`: `TypeError` for anything
/// else, `InvalidValueError` naming `what` for integers beyond the `i64` range (pyo3 would
/// raise OverflowError, which is neither).
pub(crate) fn int_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<i64> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected an int, got a bool"
        )));
    }
    let index = obj.call_method0("__index__").map_err(|_| {
        PyTypeError::new_err(format!(
            "{what}: expected an int, got {}",
            obj.get_type()
                .name()
                .map_or_else(|_| "?".into(), |n| n.to_string())
        ))
    })?;
    index.extract::<i64>().map_err(|_| {
        InvalidValueError::new_err(format!(
            "{what} = {index} is far outside the supported range"
        ))
    })
}

/// An order (integrators, relative degree, generator order): an int in `0..=MAX_ORDER`.
pub(crate) fn order_arg(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<usize> {
    crate::error::check_order(what, int_arg(obj, what)?).map_err(to_py)
}

/// `numpy.asarray(obj)` with a failure reported as `TypeError` naming `what`.
fn as_ndarray<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyUntypedArray>> {
    let py = obj.py();
    let arr = py
        .import("numpy")?
        .call_method1("asarray", (obj,))
        .map_err(|e| {
            PyTypeError::new_err(format!(
                "{what}: cannot be read as an array of real numbers ({e})"
            ))
        })?;
    arr.cast_into::<PyUntypedArray>()
        .map_err(|_| PyTypeError::new_err(format!("{what}: numpy.asarray did not give an array")))
}

/// A 1-D array of finite reals from a scalar, a sequence or an array. `what` names the argument.
///
/// Complex input -> `InvalidValueError`; 2-D or higher -> `DimensionError`; empty ->
/// `InvalidValueError`; NaN/inf -> `InvalidValueError` naming the index; anything that is not
/// numeric (strings, objects, bools) -> `TypeError`.
pub(crate) fn real_vec(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected real numbers, got a bool"
        )));
    }
    // Fast path: a contiguous 1-D float64 array is read in place (no numpy calls).
    let fast = obj
        .extract::<numpy::PyReadonlyArray1<'_, f64>>()
        .ok()
        .and_then(|a| a.as_slice().ok().map(|s| s.to_vec()));
    let v = if let Some(v) = fast {
        v
    } else if obj.is_instance_of::<PyFloat>() || obj.is_instance_of::<PyInt>() {
        vec![obj
            .extract::<f64>()
            .map_err(|e| InvalidValueError::new_err(format!("{what}: {e}")))?]
    } else {
        let arr = as_ndarray(obj, what)?;
        let kind = arr.dtype().kind();
        match kind {
            b'f' | b'i' | b'u' => {}
            b'c' => {
                return Err(InvalidValueError::new_err(format!(
                    "{what}: complex coefficients are not supported (got dtype {}); \
                     dobkit's systems have real coefficients",
                    arr.dtype()
                )))
            }
            _ => {
                return Err(PyTypeError::new_err(format!(
                    "{what}: expected real numbers, got dtype {}",
                    arr.dtype()
                )))
            }
        }
        if arr.ndim() > 1 {
            return Err(DimensionError::new_err(format!(
                "{what}: expected a 1-D array, got shape {:?} (SISO only: one polynomial per system)",
                arr.shape()
            )));
        }
        let kw = pyo3::types::PyDict::new(arr.py());
        kw.set_item("copy", false)?;
        let f = arr
            .call_method("astype", ("float64",), Some(&kw))?
            .call_method0("ravel")?;
        let ro: PyReadonlyArrayDyn<f64> = f.extract()?;
        ro.as_slice()
            .map(|s| s.to_vec())
            .unwrap_or_else(|_| ro.as_array().iter().copied().collect())
    };
    if v.is_empty() {
        return Err(InvalidValueError::new_err(format!(
            "{what} must not be empty"
        )));
    }
    check_finite(what, &v).map_err(to_py)?;
    Ok(v)
}

/// A sampling time: `None` or `0` -> continuous; a finite float `> 0` -> discrete.
pub(crate) fn sampling_time(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<f64>> {
    let Some(obj) = obj else { return Ok(None) };
    if obj.is_none() {
        return Ok(None);
    }
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(
            "dt must be None (continuous) or the sampling time in seconds; \
             dt=True (unspecified sampling time) is not supported",
        ));
    }
    let t: f64 = obj.extract().map_err(|_| {
        PyTypeError::new_err(format!(
            "dt must be None or a number, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    })?;
    if t == 0.0 {
        return Ok(None);
    }
    if !(t.is_finite() && t > 0.0) {
        return Err(InvalidValueError::new_err(format!(
            "dt must be finite and > 0 (or None / 0 for continuous time), got {t}"
        )));
    }
    Ok(Some(t))
}

/// A complex array of finite evaluation points, any shape.
pub(crate) fn complex_points<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<PyReadonlyArrayDyn<'py, Complex64>> {
    let arr = as_ndarray(obj, what)?;
    match arr.dtype().kind() {
        b'f' | b'i' | b'u' | b'c' => {}
        _ => {
            return Err(PyTypeError::new_err(format!(
                "{what}: expected numbers, got dtype {}",
                arr.dtype()
            )))
        }
    }
    let c = arr.call_method1("astype", ("complex128",))?;
    let ro: PyReadonlyArrayDyn<Complex64> = c.extract()?;
    if let Some(bad) = ro
        .as_array()
        .iter()
        .find(|z| !(z.re.is_finite() && z.im.is_finite()))
    {
        return Err(InvalidValueError::new_err(format!(
            "{what} must be finite, got {bad}"
        )));
    }
    Ok(ro)
}

/// `obj` as a numpy array of a real (integer or float) dtype: `TypeError` for bools and
/// other dtypes, and for complex ones an `InvalidValueError` when `complex_is_value` (a
/// matrix of the right kind with the wrong entries), else a `TypeError`.
fn real_ndarray<'py>(
    obj: &Bound<'py, PyAny>,
    what: &str,
    complex_is_value: bool,
) -> PyResult<Bound<'py, PyUntypedArray>> {
    if obj.is_instance_of::<PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "{what}: expected real numbers, got a bool"
        )));
    }
    let arr = as_ndarray(obj, what)?;
    match arr.dtype().kind() {
        b'f' | b'i' | b'u' => Ok(arr),
        b'c' if complex_is_value => Err(InvalidValueError::new_err(format!(
            "{what}: complex entries are not supported (got dtype {})",
            arr.dtype()
        ))),
        _ => Err(PyTypeError::new_err(format!(
            "{what}: expected real numbers, got dtype {}",
            arr.dtype()
        ))),
    }
}

/// A real matrix from a scalar (1x1), a 1-D sequence (one row, as numpy.atleast_2d) or a 2-D
/// array; finite entries. `what` names the argument.
pub(crate) fn real_matrix(obj: &Bound<'_, PyAny>, what: &str) -> PyResult<nalgebra::DMatrix<f64>> {
    let arr = real_ndarray(obj, what, true)?;
    let shape = arr.shape().to_vec();
    let (r, c) = match shape.len() {
        0 => (1, 1),
        1 => (1, shape[0]),
        2 => (shape[0], shape[1]),
        _ => {
            return Err(DimensionError::new_err(format!(
                "{what}: expected a 2-D array, got shape {shape:?}"
            )))
        }
    };
    let f = arr
        .call_method1("astype", ("float64",))?
        .call_method0("ravel")?;
    let ro: PyReadonlyArrayDyn<f64> = f.extract()?;
    let v: Vec<f64> = ro.as_array().iter().copied().collect();
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(InvalidValueError::new_err(format!(
            "{what} must be finite, got {} at ({}, {})",
            v[i],
            i / c.max(1),
            i % c.max(1)
        )));
    }
    Ok(nalgebra::DMatrix::from_row_slice(r, c, &v))
}

/// A real array of exactly `shape` (C order, flattened), finite entries; `what` names it.
pub(crate) fn real_array(
    obj: &Bound<'_, PyAny>,
    what: &str,
    shape: &[usize],
) -> PyResult<Vec<f64>> {
    let arr = real_ndarray(obj, what, false)?;
    if arr.shape() != shape {
        return Err(DimensionError::new_err(format!(
            "{what}: expected shape {shape:?}, got {:?}",
            arr.shape()
        )));
    }
    let f = arr
        .call_method1("astype", ("float64",))?
        .call_method1("reshape", (-1,))?;
    let ro: PyReadonlyArrayDyn<f64> = f.extract()?;
    let v: Vec<f64> = ro.as_array().iter().copied().collect();
    check_finite(what, &v).map_err(to_py)?;
    Ok(v)
}

/// Which of `all` the names select: all of them for `None`, one for a single string; an
/// unknown name or an empty selection is an error naming the choices.
pub(crate) fn signal_mask<const K: usize>(
    names: Option<&Bound<'_, PyAny>>,
    all: &[&str; K],
    what: &str,
) -> PyResult<[bool; K]> {
    let Some(names) = names.filter(|n| !n.is_none()) else {
        return Ok([true; K]);
    };
    let names: Vec<String> = match names.cast::<pyo3::types::PyString>() {
        Ok(one) => vec![one.to_str()?.to_owned()],
        Err(_) => names.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "{what} must be a signal name or a sequence of them, got {}",
                names
                    .get_type()
                    .name()
                    .map_or_else(|_| "?".into(), |n| n.to_string())
            ))
        })?,
    };
    if names.is_empty() {
        return Err(InvalidValueError::new_err(format!(
            "{what}: choose at least one of {all:?}"
        )));
    }
    let mut keep = [false; K];
    for name in &names {
        let i = all.iter().position(|o| o == name).ok_or_else(|| {
            InvalidValueError::new_err(format!(
                "{what}: unknown signal {name:?}; choose from {all:?}"
            ))
        })?;
        keep[i] = true;
    }
    Ok(keep)
}

/// A core matrix as a new C-ordered numpy array, as numpy makes them (nalgebra stores
/// columns; the storage of the transpose is the row-major copy, made once).
pub(crate) fn to_numpy<'py>(
    py: Python<'py>,
    m: &nalgebra::DMatrix<f64>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    use numpy::PyArrayMethods;
    let rows = m.transpose();
    numpy::PyArray1::from_slice(py, rows.as_slice()).reshape([m.nrows(), m.ncols()])
}

/// The canonical form of `to_ss(form=)`.
/// A discretisation method by name: `"zoh"`, or `"tustin"` / python-control's alias
/// `"bilinear"` with an optional prewarp frequency (`what` names the argument in errors).
pub(crate) fn parse_method(
    method: &str,
    prewarp: Option<f64>,
    what: &str,
) -> PyResult<crate::discrete::Method> {
    use crate::discrete::Method;
    match (method, prewarp) {
        ("zoh", None) => Ok(Method::Zoh),
        ("zoh", Some(w)) => Err(InvalidValueError::new_err(format!(
            "a prewarp frequency ({w}) applies to {what}='tustin' only, not 'zoh'"
        ))),
        ("tustin" | "bilinear", p) => Ok(Method::Tustin { prewarp: p }),
        (other, _) => Err(InvalidValueError::new_err(format!(
            "{what} must be 'zoh' or 'tustin' (alias 'bilinear'), got {other:?}"
        ))),
    }
}

/// A batch's error policy by name: `"raise"` or `"nan"`.
pub(crate) fn parse_on_error(on_error: &str) -> PyResult<crate::exec::OnError> {
    match on_error {
        "raise" => Ok(crate::exec::OnError::Raise),
        "nan" => Ok(crate::exec::OnError::Nan),
        other => Err(InvalidValueError::new_err(format!(
            "on_error must be 'raise' or 'nan', got {other:?}"
        ))),
    }
}

/// A batch's per-run status for Python: `"ok"`, or the failed run's error as
/// `"NumericalError: ..."` (the class the error raises as).
pub(crate) fn run_status(
    py: Python<'_>,
    runs: usize,
    failures: crate::exec::Failures,
) -> PyResult<Vec<String>> {
    let mut status = vec!["ok".to_string(); runs];
    for (i, e) in failures {
        let err = to_py(e);
        status[i] = format!("{}: {}", err.get_type(py).name()?, err.value(py));
    }
    Ok(status)
}

pub(crate) fn parse_form(form: &str) -> PyResult<crate::ss::Form> {
    use crate::ss::Form;
    match form {
        "observer" => Ok(Form::Observer),
        "controller" => Ok(Form::Controller),
        _ => Err(InvalidValueError::new_err(format!(
            "form must be 'observer' or 'controller', got {form:?}"
        ))),
    }
}

/// Above this many points a frequency response is computed with the GIL released.
const DETACH_POINTS: usize = 4096;

/// A frequency response as returned to Python.
pub(crate) type Response<'py> = PyResult<Bound<'py, numpy::PyArray1<Complex64>>>;

/// `f(omega)` of a real array `omega` as a complex numpy array: the frequency responses of
/// `TransferFunction` and `StateSpace`, the GIL released for large inputs.
pub(crate) fn response<'py>(
    py: Python<'py>,
    omega: &Bound<'py, PyAny>,
    f: impl Fn(&[f64]) -> crate::Result<Vec<Complex64>> + Send + Sync,
) -> Response<'py> {
    let w = real_vec(omega, "omega")?;
    let out = if w.len() >= DETACH_POINTS {
        py.detach(|| f(&w)).map_err(to_py)?
    } else {
        f(&w).map_err(to_py)?
    };
    Ok(numpy::PyArray1::from_vec(py, out))
}
