//! Rigid robots for section 4 of the paper: models with the dynamics of eq. (63),
//! `M(q) qdd + C(q, qd) qd + G(q) + d = u`.

pub mod control;
pub(crate) mod lanes;
pub mod model;
pub mod regressor;
pub mod run;
pub mod serial;
pub mod trajectory;
pub mod two_link;

pub use model::Robot;

/// Checks that `v` has one finite entry for each of `n` joints; the error names `what`.
pub(crate) fn check_joints(what: &str, v: &[f64], n: usize) -> crate::error::Result<()> {
    if v.len() != n {
        return Err(crate::error::Error::Dimension(format!(
            "{what} has {} entries, the robot has {n} joints",
            v.len()
        )));
    }
    crate::error::check_finite(what, v)
}
pub use serial::{merge_bodies, Joint, Link, SerialChain};
pub use trajectory::Trajectory;
pub use two_link::TwoLinkArm;

#[cfg(test)]
pub(crate) mod tests;
