//! Bindings of the DOB loop with measured frequency-response data (section 2.4): numpy arrays
//! in (viewed, not copied), numpy arrays out; :mod:`dobkit.frd` adds the data object and the
//! conversions.

use num_complex::Complex64;
use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::def::{margin_tuple, with_dob, MarginTuple};
use super::lti::{optional_tf, system_tf, PyTransferFunction};
use crate::frd::{self, FrequencyData};
use crate::py::errors::to_py;

/// The C-contiguous memory of the numpy arrays as frequency data, checked.
fn view<'a>(
    omega: &'a PyReadonlyArray1<'_, f64>,
    h: &'a PyReadonlyArray2<'_, Complex64>,
) -> PyResult<FrequencyData<'a>> {
    if h.shape()[1] != omega.len() {
        return Err(super::errors::DimensionError::new_err(format!(
            "h has {} values per measurement for {} frequencies",
            h.shape()[1],
            omega.len()
        )));
    }
    FrequencyData::new(omega.as_slice()?, h.as_slice()?).map_err(to_py)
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
    let d = view(&omega, &h)?;
    let c = optional_tf(C)?;
    let (rows, cols) = (h.shape()[0], h.shape()[1]);
    // numpy's zeros are calloc'd: the one write below is the first touch of the pages
    let arrays = [(); 3].map(|_| PyArray2::<Complex64>::zeros(py, [rows, cols], false));
    let [mut s, mut t, mut l] = arrays.each_ref().map(|a| a.readwrite());
    let (s_buf, t_buf, l_buf) = (s.as_slice_mut()?, t.as_slice_mut()?, l.as_slice_mut()?);
    let (q, omq) = with_dob(Q, nominal, |dob| {
        py.detach(|| frd::frd_loop_into(&d, dob, c.as_ref(), s_buf, t_buf, l_buf))
            .map_err(to_py)
    })?;
    let out = PyDict::new(py);
    out.set_item("Q", PyArray1::from_vec(py, q))?;
    out.set_item("1 - Q", PyArray1::from_vec(py, omq))?;
    for (name, a) in ["S", "T", "L"].iter().zip(&arrays) {
        out.set_item(*name, a)?;
    }
    Ok(out)
}

/// Core of :func:`dobkit.frd_analysis`: per measurement the peaks of ``|S|``, ``|T|`` and
/// ``|Delta T_n|`` on the data (``Delta = P / pn - 1``) with their frequencies, shape
/// ``(n, 2)`` each, and the envelope ``max_k |Delta_k|``.
#[pyfunction]
#[pyo3(name = "_frd_summary", signature = (omega, h, Q, C, nominal, pn))]
#[allow(non_snake_case)]
fn frd_summary<'py>(
    omega: PyReadonlyArray1<'py, f64>,
    h: PyReadonlyArray2<'py, Complex64>,
    Q: Option<&Bound<'py, PyAny>>,
    C: Option<&Bound<'py, PyAny>>,
    nominal: Option<&Bound<'py, PyAny>>,
    pn: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let py = omega.py();
    let d = view(&omega, &h)?;
    let c = optional_tf(C)?;
    let pn = system_tf(pn)?;
    let sum = with_dob(Q, nominal, |dob| {
        py.detach(|| frd::frd_summary(&d, dob, c.as_ref(), &pn))
            .map_err(to_py)
    })?;
    let pairs = |v: &[(f64, f64)]| -> PyResult<Bound<'py, PyArray2<f64>>> {
        let flat: Vec<f64> = v.iter().flat_map(|&(a, b)| [a, b]).collect();
        PyArray1::from_vec(py, flat).reshape([v.len(), 2])
    };
    let out = PyDict::new(py);
    out.set_item("S", pairs(&sum.s_peak)?)?;
    out.set_item("T", pairs(&sum.t_peak)?)?;
    out.set_item("robust", pairs(&sum.robust)?)?;
    out.set_item("envelope", PyArray1::from_vec(py, sum.envelope))?;
    Ok(out)
}

/// `(stable, Z, P, integrators, encirclements, pole_at_zero)` of [`frd::Nyquist`].
type NyquistTuple = (bool, i64, usize, usize, i64, bool);

/// Core of :func:`dobkit.nyquist_stability`: per measurement ``(stable, Z, P, integrators,
/// encirclements, pole_at_zero)``.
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
    let d = view(&omega, &h)?;
    let c = optional_tf(C)?;
    let v = with_dob(Q, nominal, |dob| {
        frd::nyquist(&d, dob, c.as_ref(), plant_unstable, plant_integrators).map_err(to_py)
    })?;
    Ok(v.into_iter()
        .map(|n| {
            (
                n.stable,
                n.closed_loop_unstable,
                n.open_loop_unstable,
                n.integrators,
                n.encirclements,
                n.pole_at_zero,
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
    let d = view(&omega, &h)?;
    let n = system_tf(nominal)?;
    let (rows, cols) = (h.shape()[0], h.shape()[1]);
    let u = PyArray2::<f64>::zeros(py, [rows, cols], false);
    {
        let mut rw = u.readwrite();
        let buf = rw.as_slice_mut()?;
        py.detach(|| frd::multiplicative_uncertainty_into(&d, &n, buf))
            .map_err(to_py)?;
    }
    Ok(u)
}

/// Core of :func:`dobkit.fit_weight`: ``(W, order)`` bounding ``bound`` at ``omega``.
#[pyfunction]
#[pyo3(name = "_fit_weight")]
fn fit_weight(
    omega: PyReadonlyArray1<'_, f64>,
    bound: PyReadonlyArray1<'_, f64>,
    order: usize,
) -> PyResult<(PyTransferFunction, usize)> {
    let (w, n) = frd::fit_weight(omega.as_slice()?, bound.as_slice()?, order).map_err(to_py)?;
    Ok((PyTransferFunction::wrap(w), n))
}

/// Core of :func:`dobkit.margins` on data: the eight margin numbers of a loop gain sampled
/// as ``l`` on ``omega`` (crossovers interpolated between samples).
#[pyfunction]
#[pyo3(name = "_data_margins")]
fn data_margins(
    omega: PyReadonlyArray1<'_, f64>,
    l: PyReadonlyArray1<'_, Complex64>,
) -> PyResult<MarginTuple> {
    Ok(margin_tuple(
        frd::data_margins(omega.as_slice()?, l.as_slice()?).map_err(to_py)?,
    ))
}

/// Checks frequency data as :class:`dobkit.FrequencyData` does: at least 2 positive, strictly
/// increasing frequencies, finite values (errors name the index).
#[pyfunction]
#[pyo3(name = "_frd_check")]
fn frd_check(omega: PyReadonlyArray1<'_, f64>, h: PyReadonlyArray2<'_, Complex64>) -> PyResult<()> {
    view(&omega, &h)?;
    Ok(())
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(frd_check, m)?)?;
    m.add_function(wrap_pyfunction!(data_margins, m)?)?;
    m.add_function(wrap_pyfunction!(frd_loop, m)?)?;
    m.add_function(wrap_pyfunction!(frd_summary, m)?)?;
    m.add_function(wrap_pyfunction!(nyquist, m)?)?;
    m.add_function(wrap_pyfunction!(uncertainty, m)?)?;
    m.add_function(wrap_pyfunction!(fit_weight, m)?)?;
    Ok(())
}
