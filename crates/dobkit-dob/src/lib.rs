//! dobkit's DOB layer, after Schrijver & van Dijk (2002): the Q filter of the Disturbance
//! Estimating Filter (eqs. 18-22, [`qfilter`]), Johnson's UIDO and its equivalence with a DEF
//! (eqs. 31-62, [`uido`]), the DOB loop's transfer functions and internal stability
//! (eqs. 1-17, 24-30, [`def`]), stability margins ([`margins`]), robust stability over plant
//! families ([`robust`]), frequency-response data ([`frd`]), optimal Q ([`optimal`]) and the
//! drive's C code ([`codegen`]). Built on the LTI layer, whose modules it re-exports at the
//! paths the modules here use (`crate::tf`, `crate::poly`, ...).

pub use dobkit_lti::{discrete, error, norm, pid, poly, ss, tf};

pub mod codegen;
pub mod def;
pub mod frd;
pub mod margins;
pub mod optimal;
pub mod qfilter;
pub mod robust;
pub mod uido;

#[cfg(test)]
use dobkit_lti::test_util;

pub use qfilter::{design_q, Prototype, QFilter, QSpec, UnstableZeros};
