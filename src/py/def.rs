//! Bindings of the DEF loop (eqs. 1-3, 13-17) and the feedback form (eqs. 24-30).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::norm::system_tf;
use super::qfilter::PyQFilter;
use super::tf::PyTransferFunction;
use crate::def;

/// Closed-loop transfer functions of the DOB loop of Fig. 2 (Fig. 1 without a controller).
///
/// Parameters
/// ----------
/// P : system
///     The true plant (may differ from the nominal plant Q was designed for).
/// Q : QFilter
///     The DOB filter, realised as ``Q P_n^-1 = R D_n / (F N_s)`` and ``Q``.
/// C : system, optional
///     Feedback controller, ``u_a = C (r - y_m)`` with ``y_m = y + xi``.
///
/// Returns
/// -------
/// dict
///     ``"H_ry"`` (eq. 15; ``y/u_a`` of eq. 1 without ``C``), ``"H_dy"`` (eqs. 2, 16),
///     ``"H_xiy"`` (eqs. 3, 17, sign for ``y_m = y + xi``: ``-T``), ``"S"`` (eq. 14 /
///     ``S_c (1 - Q)``), ``"T"`` (eqs. 13, 17), all over the loop's characteristic polynomial,
///     and ``"char_poly"`` (descending coefficients). Not minimal: call ``minreal()``.
///
/// Notes
/// -----
/// ``Delta = D_c (D_p (G - B) + N_p A) + N_p G N_c`` with ``G = F N_s``, ``A = R D_n``,
/// ``B = num(Q) N_s``; internal stability of the loop is ``Delta`` Hurwitz.
#[pyfunction]
#[pyo3(name = "dob_loop", signature = (P, Q, C = None))]
#[allow(non_snake_case)]
pub(crate) fn dob_loop<'py>(
    P: &Bound<'py, PyAny>,
    Q: &Bound<'py, PyQFilter>,
    C: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let py = P.py();
    let p = system_tf(P)?;
    let c = C.map(system_tf).transpose()?;
    let l = def::loop_tfs(&p, Q.get().inner(), c.as_ref())?;
    let d = PyDict::new(py);
    d.set_item("H_ry", PyTransferFunction::wrap(l.h_ry))?;
    d.set_item("H_dy", PyTransferFunction::wrap(l.h_dy))?;
    d.set_item("H_xiy", PyTransferFunction::wrap(l.h_xiy))?;
    d.set_item("S", PyTransferFunction::wrap(l.s))?;
    d.set_item("T", PyTransferFunction::wrap(l.t))?;
    d.set_item(
        "char_poly",
        PyArray1::from_vec(py, l.char_poly.to_descending()),
    )?;
    Ok(d)
}

/// The feedback form of Fig. 4 (section 2.5): ``(K, prefilter)`` with
/// ``K = (1 - Q)^-1 Q P_n^-1`` (eqs. 26, 30) and the prefilter ``P_n Q^-1``.
///
/// The integrators of ``1/(1 - Q)`` cancel exactly against the ``s`` factors of
/// ``Q P_n^-1``; ``N_u`` cancels by construction. Requires ``rho_q = rho_p``.
///
/// Raises
/// ------
/// InvalidValueError
///     When ``rho_q != rho_p`` (the restructuring of Fig. 4 is then not possible).
#[pyfunction]
#[pyo3(signature = (Q))]
#[allow(non_snake_case)]
pub(crate) fn feedback_form(
    Q: &Bound<'_, PyQFilter>,
) -> PyResult<(PyTransferFunction, PyTransferFunction)> {
    let (k, pre) = def::feedback_form(Q.get().inner())?;
    Ok((PyTransferFunction::wrap(k), PyTransferFunction::wrap(pre)))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dob_loop, m)?)?;
    m.add_function(wrap_pyfunction!(feedback_form, m)?)?;
    Ok(())
}
