//! Realisations of transfer functions in the canonical forms of section 3 (eqs. 34-38).

use nalgebra::DMatrix;

use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::tf::TransferFunction;

use super::{Form, StateSpace};

/// The one-output, many-input row `[num_1, ..., num_m] / den` in observer canonical form
/// (eqs. 34-38 with one `B` column per numerator), `n = deg den` states: minimal when the
/// numerators and `den` have no common factor. Each numerator must have degree `<= deg den`.
pub fn row_observer_ss(nums: &[Poly], den: &Poly) -> Result<StateSpace> {
    let n = den.degree();
    let lead = den.leading();
    let den = den.scale(1.0 / lead)?;
    let mut a = DMatrix::zeros(n, n);
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    for i in 0..n {
        a[(i, n - 1)] = -den.coeffs()[i];
    }
    let mut b = DMatrix::zeros(n, nums.len());
    let mut d = DMatrix::zeros(1, nums.len());
    for (j, num) in nums.iter().enumerate() {
        if num.degree() > n && !num.is_zero() {
            return Err(Error::Improper(format!(
                "an improper transfer function has no state-space realisation (numerator degree {} > denominator degree {n})",
                num.degree()
            )));
        }
        // num / den = d + r / den, deg r < n
        let (q, r) = num.scale(1.0 / lead)?.div_rem(&den)?;
        d[(0, j)] = q.coeffs()[0];
        for i in 0..n {
            b[(i, j)] = r.coeffs().get(i).copied().unwrap_or(0.0);
        }
    }
    let mut c = DMatrix::zeros(1, n);
    if n > 0 {
        c[(0, n - 1)] = 1.0;
    }
    StateSpace::new(a, b, c, d, None)
}

/// A proper SISO transfer function in the requested canonical form, with `n = deg den` states.
/// A delta-form function is realised in `delta` (`A_delta`, `B_delta`) and returned as the
/// shift form `Phi = I + dt A_delta`, `Gamma = dt B_delta`.
pub fn tf_to_ss(g: &TransferFunction, form: Form) -> Result<StateSpace> {
    if !g.is_proper() {
        return Err(Error::Improper(format!(
            "an improper transfer function has no state-space realisation (numerator degree {} > denominator degree {})",
            g.num().degree(),
            g.den().degree()
        )));
    }
    let mut obs = row_observer_ss(std::slice::from_ref(g.num()), g.den())?;
    if let (crate::tf::Var::Delta, Some(dt)) = (g.var(), g.dt()) {
        // x[k+1] = x[k] + dt (A_delta x[k] + B_delta u[k])
        let n = obs.n_states();
        obs = StateSpace::new(
            DMatrix::identity(n, n) + obs.a() * dt,
            obs.b() * dt,
            obs.c().clone(),
            obs.d().clone(),
            None,
        )?;
    }
    match form {
        Form::Observer => StateSpace::new(
            obs.a().clone(),
            obs.b().clone(),
            obs.c().clone(),
            obs.d().clone(),
            g.dt(),
        ),
        // the dual of the observer form: A^T, C^T, B^T
        Form::Controller => StateSpace::new(
            obs.a().transpose(),
            obs.c().transpose(),
            obs.b().transpose(),
            obs.d().clone(),
            g.dt(),
        ),
    }
}
