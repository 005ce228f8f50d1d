//! `dobkit.codegen`'s core: the discrete DOB estimator and its C source.

use numpy::PyArray1;
use pyo3::prelude::*;

use super::convert::real_vec;
use super::errors::InvalidValueError;
use super::qfilter::PyQFilter;
use crate::codegen::{DobFilter, Real};
use crate::py::errors::to_py;

/// ``d_hat[k] = (Q P_n^-1) y[k] - (Q z) u_prev[k]`` of a discrete Q from zero state: the
/// estimator the generated C code runs, in the same arithmetic. See
/// :func:`dobkit.codegen.estimate`.
#[pyfunction]
#[pyo3(name = "_dob_estimate")]
fn dob_estimate<'py>(
    q: &Bound<'py, PyQFilter>,
    y: &Bound<'py, PyAny>,
    u_prev: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let f = DobFilter::new(q.get().inner()).map_err(to_py)?;
    let (y, u) = (real_vec(y, "y")?, real_vec(u_prev, "u_prev")?);
    let out = q.py().detach(|| f.run(&y, &u)).map_err(to_py)?;
    Ok(PyArray1::from_vec(q.py(), out))
}

/// The derived bound on the single-precision code's deviation from the double estimator on
/// these signals; see :func:`dobkit.codegen.float_error_bound`.
#[pyfunction]
#[pyo3(name = "_dob_float_bound")]
fn dob_float_bound(
    q: &Bound<'_, PyQFilter>,
    y: &Bound<'_, PyAny>,
    u_prev: &Bound<'_, PyAny>,
) -> PyResult<f64> {
    let f = DobFilter::new(q.get().inner()).map_err(to_py)?;
    let (y, u) = (real_vec(y, "y")?, real_vec(u_prev, "u_prev")?);
    q.py().detach(|| f.float_error_bound(&y, &u)).map_err(to_py)
}

/// ``(header, source)`` of the C99 estimator; see :func:`dobkit.codegen.to_c`.
#[pyfunction]
#[pyo3(name = "_dob_c")]
fn dob_c(q: &Bound<'_, PyQFilter>, name: &str, real: &str) -> PyResult<(String, String)> {
    let real = match real {
        "double" => Real::Double,
        "float" => Real::Float,
        other => {
            return Err(InvalidValueError::new_err(format!(
                "real must be 'double' or 'float', got {other:?}"
            )))
        }
    };
    DobFilter::new(q.get().inner())
        .map_err(to_py)?
        .to_c(name, real)
        .map_err(to_py)
}

/// The Rust ``no_std`` module of the estimator; see :func:`dobkit.codegen.to_rust`.
#[pyfunction]
#[pyo3(name = "_dob_rust")]
fn dob_rust(q: &Bound<'_, PyQFilter>) -> PyResult<String> {
    Ok(DobFilter::new(q.get().inner()).map_err(to_py)?.to_rust())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dob_rust, m)?)?;
    m.add_function(wrap_pyfunction!(dob_estimate, m)?)?;
    m.add_function(wrap_pyfunction!(dob_c, m)?)?;
    m.add_function(wrap_pyfunction!(dob_float_bound, m)?)?;
    Ok(())
}
