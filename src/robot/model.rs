//! One type for the robots of section 4, so that controllers and the simulation work with
//! either: the closed-form [`TwoLinkArm`] or a [`SerialChain`] of any length.

use nalgebra::DMatrix;

use crate::error::Result;
use crate::robot::{SerialChain, TwoLinkArm};

/// A rigid robot with the dynamics of eq. (63).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Robot {
    /// The planar two-link arm in closed form.
    TwoLink(TwoLinkArm),
    /// A serial chain of revolute joints.
    Chain(SerialChain),
}

fn two(v: &[f64]) -> [f64; 2] {
    [v[0], v[1]]
}

impl Robot {
    /// The same robot through its validating constructor (for decoded values).
    pub fn revalidated(self) -> Result<Self> {
        Ok(match self {
            Robot::TwoLink(a) => Robot::TwoLink(TwoLinkArm::new(a.m, a.l, a.lc, a.inertia, a.g)?),
            Robot::Chain(c) => Robot::Chain(c.revalidated()?),
        })
    }

    /// Number of joints.
    pub fn n_joints(&self) -> usize {
        match self {
            Robot::TwoLink(_) => 2,
            Robot::Chain(c) => c.n_joints(),
        }
    }

    /// Checks that `v` has one finite entry per joint; the error names `what`.
    pub fn check(&self, what: &str, v: &[f64]) -> Result<()> {
        crate::robot::check_joints(what, v, self.n_joints())
    }

    /// `M(q)`; `q` must have `n_joints` entries (checked by the callers).
    pub fn mass_matrix(&self, q: &[f64]) -> Result<DMatrix<f64>> {
        match self {
            Robot::TwoLink(a) => {
                let m = a.mass_matrix(two(q));
                Ok(DMatrix::from_fn(2, 2, |i, j| m[i][j]))
            }
            Robot::Chain(c) => c.mass_matrix(q),
        }
    }

    /// `C(q, qd)` in the Christoffel form.
    pub fn coriolis_matrix(&self, q: &[f64], qd: &[f64]) -> Result<DMatrix<f64>> {
        match self {
            Robot::TwoLink(a) => {
                let m = a.coriolis_matrix(two(q), two(qd));
                Ok(DMatrix::from_fn(2, 2, |i, j| m[i][j]))
            }
            Robot::Chain(c) => c.coriolis_matrix(q, qd),
        }
    }

    /// `M(q) qdd + C(q, qd) qd + G(q)`: the torque that produces `qdd` (eq. 63, `d = 0`).
    pub fn inverse_dynamics(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> Result<Vec<f64>> {
        match self {
            Robot::TwoLink(a) => Ok(a.inverse_dynamics(two(q), two(qd), two(qdd)).to_vec()),
            Robot::Chain(c) => c.inverse_dynamics(q, qd, qdd),
        }
    }

    /// `G(q)`.
    pub fn gravity(&self, q: &[f64]) -> Result<Vec<f64>> {
        match self {
            Robot::TwoLink(a) => Ok(a.gravity(two(q)).to_vec()),
            Robot::Chain(c) => c.gravity(q),
        }
    }

    /// `M(q)` (row-major, `n x n`), `C(q, qd)` (row-major) and `G(q)` into caller-owned slices:
    /// no allocation for the two-link arm (the simulation's inner loop).
    pub fn mcg_into(
        &self,
        q: &[f64],
        qd: &[f64],
        m: &mut [f64],
        c: &mut [f64],
        g: &mut [f64],
    ) -> Result<()> {
        match self {
            Robot::TwoLink(a) => {
                let (mm, cc, gg) = (
                    a.mass_matrix(two(q)),
                    a.coriolis_matrix(two(q), two(qd)),
                    a.gravity(two(q)),
                );
                for i in 0..2 {
                    g[i] = gg[i];
                    for j in 0..2 {
                        m[2 * i + j] = mm[i][j];
                        c[2 * i + j] = cc[i][j];
                    }
                }
            }
            Robot::Chain(ch) => {
                let n = ch.n_joints();
                let (mm, cc) = (ch.mass_matrix(q)?, ch.coriolis_matrix(q, qd)?);
                g.copy_from_slice(&ch.gravity(q)?);
                for i in 0..n {
                    for j in 0..n {
                        m[n * i + j] = mm[(i, j)];
                        c[n * i + j] = cc[(i, j)];
                    }
                }
            }
        }
        Ok(())
    }

    /// [`Robot::forward_dynamics`] into `out` (no allocation for the two-link arm).
    pub fn forward_dynamics_into(
        &self,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        match self {
            Robot::TwoLink(a) => {
                out.copy_from_slice(&a.forward_dynamics(two(q), two(qd), two(tau)));
                Ok(())
            }
            Robot::Chain(c) => {
                out.copy_from_slice(&c.forward_dynamics(q, qd, tau)?);
                Ok(())
            }
        }
    }

    /// `qdd = M^-1 (tau - C qd - G)`.
    pub fn forward_dynamics(&self, q: &[f64], qd: &[f64], tau: &[f64]) -> Result<Vec<f64>> {
        match self {
            Robot::TwoLink(a) => Ok(a.forward_dynamics(two(q), two(qd), two(tau)).to_vec()),
            Robot::Chain(c) => c.forward_dynamics(q, qd, tau),
        }
    }
}
