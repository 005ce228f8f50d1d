//! The PID controller as one proper transfer function, the `C` of Fig. 2 in examples and
//! the report.

use crate::error::{Error, Result};
use crate::poly::Poly;
use crate::tf::TransferFunction;

/// The PID controller `kp + ki/s + kd s/(tau_f s + 1)` as one proper transfer function
/// (`tau_f` is the derivative filter's time constant; required when `kd != 0`).
pub fn pid(kp: f64, ki: f64, kd: f64, tau_f: Option<f64>) -> Result<TransferFunction> {
    for (what, v) in [("kp", kp), ("ki", ki), ("kd", kd)] {
        if !v.is_finite() {
            return Err(Error::InvalidValue(format!(
                "pid: {what} must be finite, got {v}"
            )));
        }
    }
    let tf = match (kd != 0.0, tau_f) {
        (_, Some(t)) if !(t.is_finite() && t > 0.0) => {
            return Err(Error::InvalidValue(format!(
                "pid: the derivative filter time constant tau_f must be finite and > 0, got {t}"
            )))
        }
        (true, None) => {
            return Err(Error::Improper(format!(
            "pid: kd = {kd} without a derivative filter is improper; give tau_f > 0 (kd s/(tau_f s + 1))"
        )))
        }
        (_, t) => t.unwrap_or(0.0),
    };
    // [(kp tf + kd) s^2 + (kp + ki tf) s + ki] / [s (tf s + 1)], ascending coefficients; the
    // factor s cancels exactly when ki = 0, (tf s + 1) when there is no derivative part.
    let (num, den) = match (ki != 0.0, tf != 0.0) {
        (true, true) => (vec![ki, kp + ki * tf, kp * tf + kd], vec![0.0, 1.0, tf]),
        (true, false) => (vec![ki, kp], vec![0.0, 1.0]),
        (false, true) => (vec![kp, kp * tf + kd], vec![1.0, tf]),
        (false, false) => (vec![kp], vec![1.0]),
    };
    TransferFunction::new(Poly::new(num)?, Poly::new(den)?, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pid_forms() {
        let c = pid(2.0, 0.0, 0.0, None).unwrap();
        assert_eq!(
            (c.num().coeffs(), c.den().coeffs()),
            (&[2.0][..], &[1.0][..])
        );
        let c = pid(2.0, 3.0, 0.0, None).unwrap(); // (2 s + 3)/s
        assert_eq!(
            (c.num().coeffs(), c.den().coeffs()),
            (&[3.0, 2.0][..], &[0.0, 1.0][..])
        );
        let c = pid(2.0, 0.0, 0.5, Some(0.01)).unwrap(); // (0.52 s + 2)/(0.01 s + 1)
        let w = c.eval(num_complex::Complex64::new(0.0, 7.0));
        let s = num_complex::Complex64::new(0.0, 7.0);
        let want = 2.0 + 0.5 * s / (0.01 * s + 1.0);
        assert!((w - want).norm() < 1e-13 * want.norm());
        assert!(matches!(pid(1.0, 0.0, 1.0, None), Err(Error::Improper(_))));
        assert!(matches!(
            pid(1.0, 0.0, 1.0, Some(-1.0)),
            Err(Error::InvalidValue(_))
        ));
    }
}
