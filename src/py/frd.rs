//! Bindings of the DOB loop with measured frequency-response data (section 2.4): arrays in,
//! arrays out; :mod:`dobkit.frd` adds the data object and the conversions.

use num_complex::Complex64;
use numpy::{PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::def::with_dob;
use super::lti::{system_tf, PyTransferFunction};
use crate::frd::{self, FrequencyData};

fn data(
    omega: PyReadonlyArray1<'_, f64>,
    h: PyReadonlyArray2<'_, Complex64>,
) -> PyResult<FrequencyData> {
    let omega = omega.as_array().to_vec();
    let h = h.as_array();
    let rows = h.outer_iter().map(|r| r.to_vec()).collect();
    Ok(FrequencyData::new(omega, rows)?)
}

fn rows<'py>(py: Python<'py>, v: &[Vec<Complex64>]) -> PyResult<Bound<'py, PyArray2<Complex64>>> {
    Ok(PyArray2::from_vec2(py, v)?)
}

/// Core of :func:`dobkit.frd_loop`: ``Q``, ``1 - Q`` (models) and ``S``, ``T``, ``L`` per
/// measurement on the data frequencies, with the measured true plant ``h`` (one row per
/// measurement).
#[pyfunction]
#[pyo3(name = "_frd_loop", signature = (omega, h, Q, C = None, nominal = None))]
#[allow(non_snake_case)]
fn frd_loop<'py>(
    omega: PyReadonlyArray1<'py, f64>,
    h: PyReadonlyArray2<'py, Complex64>,
    Q: Option<&Bound<'py, PyAny>>,
    C: Option<&Bound<'py, PyAny>>,
    nominal: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let py = omega.py();
    let d = data(omega, h)?;
    let c = C.filter(|c| !c.is_none()).map(system_tf).transpose()?;
    let l = with_dob(Q, nominal, |dob| {
        Ok(py.detach(|| frd::frd_loop(&d, dob, c.as_ref()))?)
    })?;
    let out = PyDict::new(py);
    out.set_item("Q", PyArray1::from_vec(py, l.q))?;
    out.set_item("1 - Q", PyArray1::from_vec(py, l.one_minus_q))?;
    out.set_item("S", rows(py, &l.s)?)?;
    out.set_item("T", rows(py, &l.t)?)?;
    out.set_item("L", rows(py, &l.l)?)?;
    Ok(out)
}

/// `(stable, Z, P, integrators, encirclements)` of [`frd::Nyquist`].
type NyquistTuple = (bool, i64, usize, usize, i64);

/// Core of :func:`dobkit.nyquist_stability`: per measurement ``(stable, Z, P, integrators,
/// encirclements)``.
#[pyfunction]
#[pyo3(name = "_nyquist", signature = (omega, h, Q, C, nominal, plant_unstable, plant_integrators))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn nyquist<'py>(
    omega: PyReadonlyArray1<'py, f64>,
    h: PyReadonlyArray2<'py, Complex64>,
    Q: Option<&Bound<'py, PyAny>>,
    C: Option<&Bound<'py, PyAny>>,
    nominal: Option<&Bound<'py, PyAny>>,
    plant_unstable: usize,
    plant_integrators: Option<usize>,
) -> PyResult<Vec<NyquistTuple>> {
    let d = data(omega, h)?;
    let c = C.filter(|c| !c.is_none()).map(system_tf).transpose()?;
    let v = with_dob(Q, nominal, |dob| {
        Ok(frd::nyquist(
            &d,
            dob,
            c.as_ref(),
            plant_unstable,
            plant_integrators,
        )?)
    })?;
    Ok(v.into_iter()
        .map(|n| {
            (
                n.stable,
                n.closed_loop_unstable,
                n.open_loop_unstable,
                n.integrators,
                n.encirclements,
            )
        })
        .collect())
}

/// Core of :func:`dobkit.multiplicative_uncertainty`: ``|P / P_n - 1|`` per measurement.
#[pyfunction]
#[pyo3(name = "_uncertainty")]
fn uncertainty<'py>(
    omega: PyReadonlyArray1<'py, f64>,
    h: PyReadonlyArray2<'py, Complex64>,
    nominal: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let py = omega.py();
    let d = data(omega, h)?;
    let n = system_tf(nominal)?;
    let u = frd::multiplicative_uncertainty(&d, &n)?;
    Ok(PyArray2::from_vec2(py, &u)?)
}

/// Core of :func:`dobkit.fit_weight`: ``(W, order)`` bounding ``bound`` at ``omega``.
#[pyfunction]
#[pyo3(name = "_fit_weight")]
fn fit_weight(
    omega: PyReadonlyArray1<'_, f64>,
    bound: PyReadonlyArray1<'_, f64>,
    order: usize,
) -> PyResult<(PyTransferFunction, usize)> {
    let (w, n) = frd::fit_weight(omega.as_slice()?, bound.as_slice()?, order)?;
    Ok((PyTransferFunction::wrap(w), n))
}

/// Checks frequency data as :class:`dobkit.FrequencyData` does: at least 2 positive, strictly
/// increasing frequencies, finite values (errors name the index).
#[pyfunction]
#[pyo3(name = "_frd_check")]
fn frd_check(omega: PyReadonlyArray1<'_, f64>, h: PyReadonlyArray2<'_, Complex64>) -> PyResult<()> {
    data(omega, h)?;
    Ok(())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(frd_check, m)?)?;
    m.add_function(wrap_pyfunction!(frd_loop, m)?)?;
    m.add_function(wrap_pyfunction!(nyquist, m)?)?;
    m.add_function(wrap_pyfunction!(uncertainty, m)?)?;
    m.add_function(wrap_pyfunction!(fit_weight, m)?)?;
    Ok(())
}
