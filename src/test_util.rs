//! Helpers shared by the unit tests of the core modules.

use nalgebra::{Matrix3, Vector3};

use crate::poly::Poly;
use crate::robot::{Link, SerialChain, TwoLinkArm};
use crate::tf::TransferFunction;

/// A continuous transfer function from ascending coefficients.
pub(crate) fn tf(n: &[f64], d: &[f64]) -> TransferFunction {
    TransferFunction::new(
        Poly::new(n.to_vec()).unwrap(),
        Poly::new(d.to_vec()).unwrap(),
        None,
    )
    .unwrap()
}

/// `(tau s + 1)^n` by repeated multiplication: exact integers times powers of `tau`.
pub(crate) fn binomial(tau: f64, n: usize) -> Poly {
    let mut r = Poly::constant(1.0);
    for _ in 0..n {
        r = &r * &Poly::new(vec![1.0, tau]).unwrap();
    }
    r
}

/// The planar two-link arm as a serial chain: joints about z, links along x, gravity -y.
pub(crate) fn planar(arm: &TwoLinkArm) -> SerialChain {
    let link = |pos: f64, m: f64, lc: f64, i: f64| Link {
        pos: Vector3::new(pos, 0.0, 0.0),
        rot: Matrix3::identity(),
        axis: Vector3::z(),
        joint_pos: Vector3::zeros(),
        mass: m,
        com: Vector3::new(lc, 0.0, 0.0),
        inertia: Matrix3::from_diagonal(&Vector3::new(i, i, i)),
    };
    SerialChain::new(
        vec![
            link(0.0, arm.m[0], arm.lc[0], arm.inertia[0]),
            link(arm.l[0], arm.m[1], arm.lc[1], arm.inertia[1]),
        ],
        Vector3::new(0.0, -arm.g, 0.0),
    )
    .unwrap()
}
