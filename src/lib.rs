//! dobkit's numerical core: disturbance observers for rigid mechanical systems, after
//! Schrijver & van Dijk, "Disturbance Observers for Rigid Mechanical Systems: Equivalence,
//! Stability, and Design", ASME J. Dyn. Sys. Meas. Control 124 (2002).
//!
//! The core has no Python dependency (`cargo test --no-default-features`); the `python`
//! feature adds the PyO3 binding layer in `py`, which only converts and maps errors.
//!
//! Conventions: polynomials are stored in ascending powers (`c[k]` multiplies `s^k`); the
//! Python surface uses descending powers, converted in [`poly::Poly::from_descending`] /
//! [`poly::Poly::to_descending`] only.

// the LTI layer, at the paths the modules here use (`crate::tf`, ...)
pub use dobkit_lti::{discrete, error, norm, pid, poly, ss, tf};
// the DOB layer, likewise
pub use dobkit_dob::{codegen, def, frd, margins, optimal, qfilter, robust, uido};

pub mod exec;
pub mod ode;
pub mod robot;
pub mod sim;

pub use discrete::{c2d, c2d_tf, Method};
#[cfg(test)]
use dobkit_lti::test_util;

pub use error::{Error, Result};
pub use norm::{hinf_norm, peak_gain, Peak};
pub use poly::Poly;
pub use qfilter::{design_q, Prototype, QFilter, QSpec, UnstableZeros};
pub use ss::{place_observer, tf_to_ss, Form, StateSpace};
pub use tf::TransferFunction;

#[cfg(feature = "python")]
mod py;
