//! `dobkit.peak_gain`, `dobkit.hinf_norm`.

use pyo3::prelude::*;

use super::lti::system_tf;
use crate::norm;
use crate::py::errors::to_py;

/// Peak gain ``sup_omega |G(j omega)|`` of a SISO system, exactly to rounding.
///
/// Parameters
/// ----------
/// sys : TransferFunction, control.TransferFunction or (num, den)
///     Continuous or discrete (then the supremum over the unit circle, ``omega`` in
///     ``[0, pi/dt]``). Stability is not required.
///
/// Returns
/// -------
/// peak : float
/// omega : float
///     Where the supremum is attained, rad/s; ``inf`` when it is approached as
///     ``omega -> inf``, ``0.0`` at DC.
///
/// Raises
/// ------
/// UnstableError
///     A pole on the imaginary axis (unit circle): the peak is infinite.
/// NumericalError
///     A pole so close to the axis (relative distance ~1e-14) that double precision cannot
///     tell the peak; never a claim of instability for a stable system.
/// ImproperError
///     An improper system: the peak is infinite at ``omega -> inf``.
///
/// Notes
/// -----
/// With ``x = omega**2``, ``|G|**2 = A(x)/B(x)`` for real polynomials, and an interior maximum is
/// a real positive root of ``A' B - A B'``. Those roots are found at every scale (the Newton
/// polygon splits roots decades apart, so a rounding-level ``1e-16 s**3`` numerator term
/// cannot hide the peak); with DC and ``omega -> inf`` (``z = -1``) they are the candidates,
/// each refined locally, and the answer is always an evaluated ``|G|``. A verification grid
/// over the span of the pole and zero scales refines from any point above it. Discrete
/// systems go through the bilinear image, whose coefficients are exact sums rounded once
/// (Tustin ``(z + 1)**k`` factors give exact zeros). No grid can miss a narrow peak, as
/// python-control's ``linfnorm`` and log grids do. This is the check of section 2.4, step 5:
/// ``||Q||inf`` and ``||1 - Q||inf``.
///
/// Examples
/// --------
/// A lightly damped resonance, ``1/(s^2 + 0.2 s + 1)``: its peak ``1/(2 zeta sqrt(1 - zeta^2))``
/// at ``omega = sqrt(1 - 2 zeta^2)``, with no frequency grid.
///
/// >>> zeta = 0.1
/// >>> gain, omega = dobkit.peak_gain(dobkit.tf([1], [1, 2 * zeta, 1]))
/// >>> bool(abs(gain - 1 / (2 * zeta * np.sqrt(1 - zeta**2))) < 1e-13)  # a few ulps
/// True
/// >>> bool(abs(omega - np.sqrt(1 - 2 * zeta**2)) < 1e-13)
/// True
#[pyfunction]
pub(crate) fn peak_gain(sys: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    let p = norm::peak_gain(&system_tf(sys)?).map_err(to_py)?;
    Ok((p.gain, p.omega))
}

/// H-infinity norm of a stable SISO system: :func:`peak_gain` after a stability check.
///
/// Returns
/// -------
/// peak : float
/// omega : float
///
/// Raises
/// ------
/// UnstableError
///     For an unstable system, naming its rightmost pole.
///
/// Examples
/// --------
/// >>> gain, omega = dobkit.hinf_norm(dobkit.tf([1], [1, 0.2, 1]))
/// >>> round(gain, 12)
/// 5.025189076296
/// >>> dobkit.hinf_norm(dobkit.tf([1], [1, -1]))  # not stable: no H-infinity norm
/// Traceback (most recent call last):
///     ...
/// dobkit.UnstableError: ...
#[pyfunction]
pub(crate) fn hinf_norm(sys: &Bound<'_, PyAny>) -> PyResult<(f64, f64)> {
    let p = norm::hinf_norm(&system_tf(sys)?).map_err(to_py)?;
    Ok((p.gain, p.omega))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(peak_gain, m)?)?;
    m.add_function(wrap_pyfunction!(hinf_norm, m)?)?;
    Ok(())
}
