//! Bindings of section 4: the robot models, desired trajectories, the tracking controllers and
//! closed-loop runs, one file each.

use pyo3::prelude::*;

use crate::py::convert::real_vec;
use crate::py::errors::{DimensionError, InvalidValueError};

mod controllers;
mod models;
mod simulate;
mod trajectory;

/// A per-joint parameter: `n` values, or one value for every joint.
pub(super) fn per_joint(obj: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<f64>> {
    let v = real_vec(obj, what)?;
    match v.len() {
        1 => Ok(vec![v[0]; n]),
        m if m == n => Ok(v),
        m => Err(DimensionError::new_err(format!(
            "{what}: expected 1 or {n} values (one per joint), got {m}"
        ))),
    }
}

pub(super) fn encode<T: serde::Serialize>(value: &T) -> PyResult<Vec<u8>> {
    postcard::to_stdvec(value)
        .map_err(|e| InvalidValueError::new_err(format!("pickling failed: {e}")))
}

pub(super) fn decode<'a, T: serde::Deserialize<'a>>(bytes: &'a [u8], what: &str) -> PyResult<T> {
    let bad = |why: String| {
        InvalidValueError::new_err(format!("{what}: not a dobkit pickle of one ({why})"))
    };
    let (value, rest) = postcard::take_from_bytes(bytes).map_err(|e| bad(e.to_string()))?;
    if !rest.is_empty() {
        return Err(bad(format!("{} bytes left over", rest.len())));
    }
    Ok(value)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    models::register(m)?;
    trajectory::register(m)?;
    controllers::register(m)?;
    simulate::register(m)?;
    Ok(())
}
