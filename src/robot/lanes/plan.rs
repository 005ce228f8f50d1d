//! Which runs the kernel takes, and their numbers in the kernel's form ([`Plan`]).

use crate::ode::Integrator;
use crate::robot::control::{Controller, Tracking};
use crate::robot::model::Robot;
use crate::robot::run::RunSpec;
use crate::robot::trajectory::Trajectory;
use crate::robot::{SerialChain, TwoLinkArm};

use super::chain;

/// The controller forms the kernel runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Kind {
    Dob,
    Passivity,
}

/// The robots the kernel steps: the two-link arm in closed form, or a serial chain of at
/// most [`chain::MAX_JOINTS`] joints (its number of joints).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Body {
    TwoLink,
    Chain(usize),
}

/// What must be equal across the runs of a lane group (the per-run numbers may differ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Shape {
    pub(super) kind: Kind,
    pub(super) body: Body,
    pub(super) model: bool,
    pub(super) quintic: bool,
    pub(super) integrator: Integrator,
    pub(super) limited: bool,
}

/// A run's robot and controller model, of one [`Body`] (the model `None` without one).
#[derive(Clone, Copy, Debug)]
pub(super) enum Robots<'a> {
    TwoLink(TwoLinkArm, Option<TwoLinkArm>),
    Chain(&'a SerialChain, Option<&'a SerialChain>),
}

/// One run's numbers for the kernel, from the general types: per joint (`n` entries) unless
/// said otherwise.
#[derive(Clone, Debug)]
pub(crate) struct Plan<'a> {
    pub(crate) shape: Shape,
    pub(super) robots: Robots<'a>,
    /// `Mbar`, the velocity gain (`c` or `K_v`), the DOB's `1 - e^(-dt/tau)` (passivity: 0),
    /// `zeta`, `lam`.
    pub(super) mbar: Vec<f64>,
    pub(super) kv: Vec<f64>,
    pub(super) gain: Vec<f64>,
    pub(super) zeta: Vec<f64>,
    pub(super) lam: Vec<f64>,
    /// Sinusoid `(c, a, w, phi)` or quintic `(q0, q1, _, _)`.
    pub(super) traj: [Vec<f64>; 4],
    /// The quintic's `(t0, t1)`.
    pub(super) times: [f64; 2],
    pub(super) constant: Vec<f64>,
    pub(super) coulomb: Vec<f64>,
    pub(super) viscous: Vec<f64>,
    pub(super) limit: Vec<f64>,
}

/// `v`, or `n` zeros for an empty `v` (a disturbance not given).
fn full(v: &[f64], n: usize) -> Vec<f64> {
    if v.is_empty() {
        vec![0.0; n]
    } else {
        v.to_vec()
    }
}

/// The kernel's plan for a run, or `None` when the run is not of its form (the general
/// engine runs it).
pub(crate) fn plan<'a>(
    robot: &'a Robot,
    controller: &'a Controller,
    traj: &Trajectory,
    spec: &RunSpec,
) -> Option<Plan<'a>> {
    if spec.continuous {
        return None;
    }
    let model = match controller {
        Controller::Dob(c) => c.model.as_ref(),
        Controller::Passivity(c) => c.model.as_ref(),
        _ => return None,
    };
    let n = robot.n_joints();
    let (body, robots) = match (robot, model) {
        (Robot::TwoLink(arm), None) => (Body::TwoLink, Robots::TwoLink(*arm, None)),
        (Robot::TwoLink(arm), Some(Robot::TwoLink(m))) => {
            (Body::TwoLink, Robots::TwoLink(*arm, Some(*m)))
        }
        (Robot::Chain(c), None) if n <= chain::MAX_JOINTS => {
            (Body::Chain(n), Robots::Chain(c, None))
        }
        (Robot::Chain(c), Some(Robot::Chain(m))) if n <= chain::MAX_JOINTS => {
            (Body::Chain(n), Robots::Chain(c, Some(m)))
        }
        _ => return None,
    };
    let (kind, gains, mbar, kv, gain) = match controller {
        Controller::Dob(c) => (
            Kind::Dob,
            &c.gains,
            &c.mbar,
            &c.kv,
            c.filter_gain().to_vec(),
        ),
        Controller::Passivity(c) => (Kind::Passivity, &c.gains, &c.mbar, &c.kv, vec![0.0; n]),
        _ => return None,
    };
    let Tracking::Eq71 { zeta, lam } = gains else {
        return None;
    };
    let (quintic, traj, times) = match traj {
        Trajectory::Sinusoid { c, a, w, phi } => (
            false,
            [c.clone(), a.clone(), w.clone(), phi.clone()],
            [0.0; 2],
        ),
        Trajectory::Quintic { q0, q1, t0, t1 } => (
            true,
            [q0.clone(), q1.clone(), vec![0.0; n], vec![0.0; n]],
            [*t0, *t1],
        ),
        Trajectory::Sampled { .. } => return None,
    };
    let d = &spec.disturbance;
    Some(Plan {
        shape: Shape {
            kind,
            body,
            model: model.is_some(),
            quintic,
            integrator: spec.integrator,
            limited: spec.torque_limit.is_some(),
        },
        robots,
        mbar: mbar.clone(),
        kv: kv.clone(),
        gain,
        zeta: zeta.clone(),
        lam: lam.clone(),
        traj,
        times,
        constant: full(&d.constant, n),
        coulomb: full(&d.coulomb, n),
        viscous: full(&d.viscous, n),
        limit: full(spec.torque_limit.as_deref().unwrap_or(&[]), n),
    })
}
