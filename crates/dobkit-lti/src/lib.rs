//! dobkit's LTI layer: the polynomial and transfer-function algebra the disturbance observers
//! of Schrijver & van Dijk (2002) are designed with. Polynomials ([`poly`]) and their maps
//! between variables, SISO transfer functions in `s`, `z` or `delta` ([`tf`]), state space
//! ([`ss`]), the H-infinity norm and peaks ([`norm`]), sampling ([`discrete`]) and the PID
//! controllers of the examples ([`pid`]).
//!
//! Conventions: polynomials are stored in ascending powers (`c[k]` multiplies `s^k`); the
//! Python surface uses descending powers, converted in [`poly::Poly::from_descending`] /
//! [`poly::Poly::to_descending`] only.

pub mod discrete;
pub mod error;
pub mod norm;
pub mod pid;
pub mod poly;
pub mod ss;
pub mod tf;

/// Helpers the unit tests of this crate and of the layers above share.
#[cfg(any(test, feature = "test-util"))]
#[doc(hidden)]
pub mod test_util;

pub use discrete::{c2d, c2d_tf, Method};
pub use error::{Error, Result};
pub use norm::{hinf_norm, peak_gain, Peak};
pub use poly::Poly;
pub use ss::{place_observer, tf_to_ss, Form, StateSpace};
pub use tf::TransferFunction;
