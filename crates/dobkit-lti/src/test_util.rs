//! Helpers shared by the unit tests of the core modules.

use crate::poly::Poly;
use crate::tf::TransferFunction;

/// A continuous transfer function from ascending coefficients.
pub fn tf(n: &[f64], d: &[f64]) -> TransferFunction {
    TransferFunction::new(
        Poly::new(n.to_vec()).unwrap(),
        Poly::new(d.to_vec()).unwrap(),
        None,
    )
    .unwrap()
}

/// `(tau s + 1)^n` by repeated multiplication: exact integers times powers of `tau`.
pub fn binomial(tau: f64, n: usize) -> Poly {
    let mut r = Poly::constant(1.0);
    for _ in 0..n {
        r = &r * &Poly::new(vec![1.0, tau]).unwrap();
    }
    r
}
