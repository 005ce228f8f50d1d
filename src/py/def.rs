//! Bindings of the DEF loop (eqs. 1-3, 13-17) and the feedback form (eqs. 24-30).

use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::errors::InvalidValueError;
use super::lti::PyTransferFunction;
use super::lti::{optional_tf, system_tf};
use super::qfilter::PyQFilter;
use crate::def::{self, Dob};
use crate::py::errors::to_py;

/// Closed-loop transfer functions of the DOB loop of Fig. 2 (Fig. 1 without a controller).
///
/// Parameters
/// ----------
/// P : system
///     The true plant (may differ from the nominal plant Q was designed for). For a
///     sampled loop (a discrete Q or C) the discrete plant: its ZOH image ``c2d(P, Ts)``,
///     times ``z**-d`` for a computation delay of ``d`` samples.
/// Q : QFilter, system or None
///     The DOB filter. A :class:`QFilter` is realised as ``Q P_n^-1 = R D_n / (F N_s)`` and
///     ``Q`` on the plant it was designed for; any other proper Q needs ``nominal`` and its
///     ``Q P_n^-1`` is made minimal by a gcd; None is the loop without DOB.
/// C : system, optional
///     Feedback controller, ``u_a = C (r - y_m)`` with ``y_m = y + xi``.
/// nominal : system, optional
///     ``P_n`` for a Q that is not a QFilter.
/// delay : int, default 0
///     A computation delay of that many samples at the plant input of a sampled loop: the
///     command reaches ``P`` as ``z**-delay``, ``d`` enters after the delay line, so
///     ``H_dy`` is ``y = P (z**-delay u + d)``'s.
///
/// Returns
/// -------
/// dict
///     ``"H_ry"`` (eq. 15; ``y/u_a`` of eq. 1 without ``C``), ``"H_dy"`` (eqs. 2, 16),
///     ``"H_xiy"`` (eqs. 3, 17, sign for ``y_m = y + xi``: ``-T``), ``"S"`` (eq. 14 /
///     ``S_c (1 - Q)``), ``"T"`` (eqs. 13, 17), all over the loop's characteristic polynomial,
///     ``"char_poly"`` (descending coefficients, in ``s``, or in ``delta = (z - 1)/dt`` for a
///     sampled loop), ``"dt"`` (``None`` in continuous time) and ``"L"``, the loop gain broken
///     at the plant input ``P (C + Q P_n^-1) / (1 - Q)``, whose margins
///     (:func:`dobkit.margins`) are the DOB loop's. Not minimal: call
///     ``minreal()``.
///
/// Raises
/// ------
/// TimebaseError
///     Blocks in different timebases, e.g. a continuous plant with a discrete Q (pass the
///     plant's ZOH image).
///
/// Notes
/// -----
/// ``Delta = D_c (D_p (G - B) + N_p A) + N_p G N_c`` with ``Q P_n^-1 = A / G``, ``Q = B / G``;
/// internal stability of the loop is ``Delta`` Hurwitz (a sampled loop: its roots, in
/// delta, inside the image of the unit disc). The sampled loop is the same elimination at
/// the sampling instants, every polynomial in delta (docs/digital.md).
///
/// Examples
/// --------
/// >>> P = dobkit.tf([1], [2.0, 0, 0])
/// >>> Q = dobkit.design_q(P, integrators=2, cutoff=100.0)
/// >>> C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
/// >>> loop = dobkit.dob_loop(P, Q, C)
/// >>> sorted(loop)
/// ['H_dy', 'H_ry', 'H_xiy', 'L', 'S', 'T', 'char_poly', 'dt']
/// >>> bool(np.all(np.roots(loop["char_poly"][::-1]).real < 0))  # internally stable
/// True
/// >>> (loop["S"] + loop["T"]).minreal().allclose(dobkit.tf([1], [1]))  # S + T = 1
/// True
#[pyfunction]
#[pyo3(name = "dob_loop", signature = (P, Q, C = None, *, nominal = None, delay = 0))]
#[allow(non_snake_case)]
pub(crate) fn dob_loop<'py>(
    P: &Bound<'py, PyAny>,
    Q: Option<&Bound<'py, PyAny>>,
    C: Option<&Bound<'py, PyAny>>,
    nominal: Option<&Bound<'py, PyAny>>,
    delay: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let py = P.py();
    let p = system_tf(P)?;
    let c = optional_tf(C)?;
    let l = with_dob(Q, nominal, |dob| {
        def::loop_tfs_delayed(&p, dob, c.as_ref(), delay).map_err(to_py)
    })?;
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
    d.set_item("dt", l.dt)?;
    d.set_item("L", PyTransferFunction::wrap(l.l_in))?;
    Ok(d)
}

/// The DOB of a loop from its Python arguments: a QFilter, a proper Q with its ``nominal``, or
/// None (no DOB).
pub(crate) fn with_dob<R>(
    q: Option<&Bound<'_, PyAny>>,
    nominal: Option<&Bound<'_, PyAny>>,
    f: impl FnOnce(Dob<'_>) -> PyResult<R>,
) -> PyResult<R> {
    match q.filter(|q| !q.is_none()) {
        None => f(Dob::None),
        Some(q) => match q.cast::<PyQFilter>() {
            Ok(qf) => f(Dob::Def(qf.get().inner())),
            Err(_) => {
                let n = nominal.filter(|n| !n.is_none()).ok_or_else(|| {
                    InvalidValueError::new_err(
                        "a Q that is not a QFilter needs its nominal plant: dob_loop(P, Q, C, nominal=P_n)",
                    )
                })?;
                let (q, n) = (system_tf(q)?, system_tf(n)?);
                f(Dob::Filter { q: &q, nominal: &n })
            }
        },
    }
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
///
/// Examples
/// --------
/// ``Q = 1/(tau s + 1)`` on a mass ``1/(m s^2)`` gives eq. (24)'s feedback form:
///
/// >>> P_n = dobkit.tf([1], [2.0, 0, 0])
/// >>> Q = dobkit.design_q(P_n, integrators=1, cutoff=100.0, relative_degree=2)
/// >>> F, H = dobkit.feedback_form(Q)
/// >>> F.is_proper(), H.is_proper()
/// (True, True)
#[pyfunction]
#[pyo3(signature = (Q))]
#[allow(non_snake_case)]
pub(crate) fn feedback_form(
    Q: &Bound<'_, PyQFilter>,
) -> PyResult<(PyTransferFunction, PyTransferFunction)> {
    let (k, pre) = def::feedback_form(Q.get().inner()).map_err(to_py)?;
    Ok((PyTransferFunction::wrap(k), PyTransferFunction::wrap(pre)))
}

/// The eight numbers of [`crate::margins::Margins`], in its field order.
pub(crate) type MarginTuple = (f64, f64, f64, f64, f64, f64, f64, f64);

/// The margins in their field order.
pub(crate) fn margin_tuple(m: crate::margins::Margins) -> MarginTuple {
    (
        m.gain,
        m.gain_omega,
        m.phase,
        m.phase_omega,
        m.delay,
        m.delay_omega,
        m.modulus,
        m.modulus_omega,
    )
}

/// Stability margins of a loop gain ``L``, exact (from the crossing polynomials, no grid).
///
/// Parameters
/// ----------
/// L : system
///     The loop gain, proper, continuous or discrete; for the DOB loop the ``"L"`` of
///     :func:`dob_loop` (broken at the plant input), or :meth:`Loop.margins`.
///
/// Returns
/// -------
/// tuple
///     ``(gain, gain_omega, phase, phase_omega, delay, delay_omega, modulus, modulus_omega)``:
///     the gain margin ``1/|L|`` at the phase crossover where it is smallest, the phase margin
///     in degrees at the gain crossover where it is smallest, the delay margin in seconds
///     (smallest ``PM / w``; 0 when a phase margin is not positive) and the modulus margin
///     ``min |1 + L|``, each with its frequency in rad/s (``inf`` and ``nan`` when there is no
///     crossover). :func:`dobkit.margins` wraps it as a :class:`dobkit.Margins`.
///
/// Raises
/// ------
/// ImproperError
///     An improper loop gain.
/// InvalidValueError
///     The zero loop gain.
#[pyfunction]
#[pyo3(name = "_margins")]
#[allow(non_snake_case)]
fn margins(L: &Bound<'_, PyAny>) -> PyResult<MarginTuple> {
    Ok(margin_tuple(
        crate::margins::margins(&system_tf(L)?).map_err(to_py)?,
    ))
}

/// Positional core of :func:`dobkit.max_cutoff_for_delay`: the nominal ``plant``, the
/// ``delay`` in seconds, the controller (or None), ``integrators``, the prototype name
/// (``"binomial"`` or ``"butterworth"``), the cutoff range and ``rtol``.
#[pyfunction]
#[pyo3(name = "_max_cutoff_for_delay")]
#[allow(clippy::too_many_arguments)]
fn max_cutoff_for_delay(
    plant: &Bound<'_, PyAny>,
    delay: f64,
    controller: Option<&Bound<'_, PyAny>>,
    integrators: &Bound<'_, PyAny>,
    prototype: &str,
    low: f64,
    high: f64,
    rtol: f64,
) -> PyResult<Option<f64>> {
    let p = system_tf(plant)?;
    let c = optional_tf(controller)?;
    let prototype = match prototype {
        "binomial" => crate::qfilter::Prototype::Binomial,
        "butterworth" => crate::qfilter::Prototype::Butterworth,
        other => {
            return Err(InvalidValueError::new_err(format!(
                "prototype must be 'binomial' or 'butterworth', got {other:?}"
            )))
        }
    };
    let spec = crate::qfilter::QSpec {
        integrators: super::convert::order_arg(integrators, "integrators")?,
        prototype,
        ..crate::qfilter::QSpec::default()
    };
    let range = (low, high);
    plant
        .py()
        .detach(|| crate::margins::max_cutoff_for_delay(&p, &spec, c.as_ref(), delay, range, rtol))
        .map_err(to_py)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(max_cutoff_for_delay, m)?)?;
    m.add_function(wrap_pyfunction!(margins, m)?)?;
    m.add_function(wrap_pyfunction!(dob_loop, m)?)?;
    m.add_function(wrap_pyfunction!(feedback_form, m)?)?;
    Ok(())
}
