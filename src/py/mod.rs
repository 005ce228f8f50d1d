//! The PyO3 binding layer: thin wrappers, numpy conversion and error mapping only.
//! Numerics stay in the core modules.

use pyo3::prelude::*;

mod codegen;
mod convert;
mod def;
pub(crate) mod errors;
mod format;
mod frd;
mod interrupt;
mod lti;
mod norm;
mod optimal;
mod qfilter;
mod robot;
mod robust;
mod sim;
mod ss;
mod tf;
mod uido;

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    errors::register(m)?;
    lti::register(m)?;
    norm::register(m)?;
    ss::register(m)?;
    qfilter::register(m)?;
    def::register(m)?;
    uido::register(m)?;
    robot::register(m)?;
    sim::register(m)?;
    codegen::register(m)?;
    robust::register(m)?;
    frd::register(m)?;
    optimal::register(m)?;
    Ok(())
}
