//! Rigid robots for section 4 of the paper: models with the dynamics of eq. (63),
//! `M(q) qdd + C(q, qd) qd + G(q) + d = u`.

pub mod control;
pub mod model;
pub mod run;
pub mod serial;
pub mod trajectory;
pub mod two_link;

pub use model::Robot;
pub use serial::{merge_bodies, Link, SerialChain};
pub use trajectory::Trajectory;
pub use two_link::TwoLinkArm;

#[cfg(test)]
pub(crate) mod tests;
