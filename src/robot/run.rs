//! The closed-loop simulation of a robot under a controller of [`crate::robot::control`],
//! sampled every `dt` with the torque held over each step, single runs and batches.
//!
//! All unsafe code of the robot engine is here: the outputs are allocated uninitialised and
//! written once by the runs (`TrackingRun::blocks`); a run writes every entry of each
//! recorded block before it returns `Ok` (`simulate_into`), which is what
//! `TrackingRun::set_written` relies on.

// Index loops over joint vectors and row-major matrices read as the equations they implement.
#![allow(clippy::needless_range_loop)]

use std::mem::MaybeUninit;

use crate::error::{check_finite, Error, Result};
use crate::exec::{sort_failures, Failures, OnError, Stop};
use crate::ode::{JointVec, Mechanical, Rk4, Vector};
use crate::robot::control::{check_dt, positive, Controller, Sample};
use crate::robot::lanes;
use crate::robot::model::Robot;
use crate::robot::trajectory::Trajectory;
use crate::sim::Friction;

pub use crate::ode::Integrator;

/// Disturbances acting on the robot: `tau_robot = u - d` with
/// `d = constant + coulomb sign(qd) + viscous qd` ([`Friction`] per joint, opposing the motion; a constant
/// `d` is a load torque). Model error is a controller model different from the robot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Disturbance {
    /// Constant torques.
    pub constant: Vec<f64>,
    /// Coulomb friction levels (>= 0).
    pub coulomb: Vec<f64>,
    /// Viscous coefficients (>= 0).
    pub viscous: Vec<f64>,
}

impl Disturbance {
    fn validate(&self, n: usize) -> Result<()> {
        for (name, v) in [
            ("constant", &self.constant),
            ("coulomb", &self.coulomb),
            ("viscous", &self.viscous),
        ] {
            if !v.is_empty() && v.len() != n {
                return Err(Error::Dimension(format!(
                    "disturbance {name} has {} entries, the robot has {n} joints",
                    v.len()
                )));
            }
            check_finite(name, v)?;
        }
        for (name, v) in [("coulomb", &self.coulomb), ("viscous", &self.viscous)] {
            if let Some(i) = v.iter().position(|x| *x < 0.0) {
                return Err(Error::InvalidValue(format!(
                    "disturbance {name}[{i}] must be >= 0, got {}",
                    v[i]
                )));
            }
        }
        Ok(())
    }

    /// `tau_robot = u - d(qd)` into `out`.
    #[inline]
    fn apply(&self, u: &[f64], qd: &[f64], out: &mut [f64]) {
        let at = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(0.0);
        for i in 0..qd.len() {
            let friction = Friction {
                coulomb: at(&self.coulomb, i),
                viscous: at(&self.viscous, i),
                smoothing: None,
            };
            out[i] = u[i] - at(&self.constant, i) - friction.force(qd[i]);
        }
    }
}

/// Options of one closed-loop run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// Duration, s (`round(t_final / dt)` samples).
    pub t_final: f64,
    /// Start state; the trajectory's start by default.
    pub start: Option<(Vec<f64>, Vec<f64>)>,
    /// Disturbances on the robot.
    pub disturbance: Disturbance,
    /// Integrator.
    pub integrator: Integrator,
    /// Symmetric torque limits per joint (the applied torque is clipped).
    pub torque_limit: Option<Vec<f64>>,
    /// Which of [`SIGNALS`] to record (the others come back empty): a large batch that needs
    /// only the tracking errors keeps a fifth of the memory.
    pub record: [bool; 5],
    /// The controller in continuous time: its state integrated with the robot's by the same
    /// integrator (RK4 only), the torque evaluated at every stage instead of held. For
    /// comparison with the paper's continuous analysis; the sampled runs converge to it at
    /// O(dt).
    pub continuous: bool,
}

/// The recorded signals of a run, in the order of [`RunSpec::record`].
pub const SIGNALS: [&str; 5] = ["q", "qd", "tau", "e", "d_hat"];

/// Closed-loop tracking runs sampled at `t = k dt`: each signal flat, run-major, then
/// joint-major (`x[(r * n + i) * N + k]` is run `r`, joint `i`, sample `k`: numpy's
/// `(n_runs, n_joints, N)` layout; a single run has `runs = 1`). Signals not recorded
/// ([`RunSpec::record`]) are empty.
#[derive(Clone, Debug, PartialEq)]
pub struct TrackingRun {
    /// Number of runs.
    pub runs: usize,
    /// Number of joints.
    pub n: usize,
    /// Sample times `k dt` (shared by the runs).
    pub t: Vec<f64>,
    /// Joint positions.
    pub q: Vec<f64>,
    /// Joint velocities.
    pub qd: Vec<f64>,
    /// Torques applied over each step (after the limit).
    pub tau: Vec<f64>,
    /// Tracking errors `q - q_d(t)`.
    pub e: Vec<f64>,
    /// The DOB's estimates (zeros without a DOB).
    pub d_hat: Vec<f64>,
}

impl TrackingRun {
    /// Room for the outputs of `runs` runs of `steps` samples at `dt` (none for the signals
    /// not recorded), allocated fallibly (an error instead of an abort) and not initialised:
    /// the runs write every entry once, so nothing clears megabytes first (serially, before
    /// a batch's workers start).
    fn alloc(runs: usize, n: usize, steps: usize, dt: f64, record: &[bool; 5]) -> Result<Self> {
        let len = runs * n * steps;
        let room = |recorded: bool| -> Result<Vec<f64>> {
            let mut v = Vec::new();
            if recorded {
                v.try_reserve_exact(len).map_err(|_| {
                    Error::OutOfMemory(format!(
                        "not enough memory for the outputs of {runs} run(s) of {steps} steps of {n} joints ({:.1} MB per signal); shorten the runs or record fewer signals",
                        len as f64 * 8.0 / 1e6
                    ))
                })?;
            }
            Ok(v)
        };
        let [q, qd, tau, e, d_hat] = *record;
        Ok(Self {
            runs,
            n,
            t: (0..steps).map(|k| k as f64 * dt).collect(),
            q: room(q)?,
            qd: room(qd)?,
            tau: room(tau)?,
            e: room(e)?,
            d_hat: room(d_hat)?,
        })
    }

    fn fields(&mut self) -> [&mut Vec<f64>; 5] {
        [
            &mut self.q,
            &mut self.qd,
            &mut self.tau,
            &mut self.e,
            &mut self.d_hat,
        ]
    }

    /// One `(n_joints, N)` block per run and recorded signal (empty for the others), for the
    /// runs to write in parallel.
    fn blocks(&mut self, record: &[bool; 5]) -> Vec<Block<'_>> {
        let (runs, size) = (self.runs, self.n * self.t.len());
        // arrays map in order: `keep` walks the record alongside
        let mut keep = record.iter();
        let fields = self.fields().map(|v| {
            let len = if *keep.next().expect("five signals") {
                runs * size
            } else {
                0
            };
            &mut v.spare_capacity_mut()[..len]
        });
        split_blocks(fields, runs, size)
    }

    /// The recorded signals hold their values.
    ///
    /// # Safety
    /// Every entry of every block of [`TrackingRun::blocks`] has been written: each run's
    /// [`simulate_into`] returned `Ok` (it writes all `n_joints x N` entries of each recorded
    /// signal before it returns `Ok`).
    unsafe fn set_written(&mut self, record: &[bool; 5]) {
        let len = self.runs * self.n * self.t.len();
        for (v, keep) in self.fields().into_iter().zip(record) {
            if *keep {
                // SAFETY: capacity >= len (alloc), the entries are initialised (the caller)
                unsafe { v.set_len(len) };
            }
        }
    }
}

/// Each recorded signal (`fields[s]`, empty when not recorded) cut into one block per run.
fn split_blocks(fields: [&mut [MaybeUninit<f64>]; 5], runs: usize, size: usize) -> Vec<Block<'_>> {
    let mut blocks: Vec<Block<'_>> = (0..runs).map(|_| [(); 5].map(|_| &mut [][..])).collect();
    for (s, v) in fields.into_iter().enumerate() {
        if !v.is_empty() && size > 0 {
            for (r, chunk) in v.chunks_mut(size).enumerate() {
                blocks[r][s] = chunk;
            }
        }
    }
    blocks
}

/// One run's part of a [`TrackingRun`]: its signals in the order of [`SIGNALS`].
type Block<'a> = [&'a mut [MaybeUninit<f64>]; 5];

/// A checked run: its number of samples and its start state.
struct Start {
    steps: usize,
    q0: Vec<f64>,
    qd0: Vec<f64>,
}

/// Checks a run's input.
fn prepare(
    robot: &Robot,
    controller: &Controller,
    traj: &Trajectory,
    dt: f64,
    spec: &RunSpec,
) -> Result<Start> {
    let n = robot.n_joints();
    check_dt(dt)?;
    if controller.n_joints() != n || traj.n_joints() != n {
        return Err(Error::Dimension(format!(
            "the robot has {n} joints, the controller {}, the trajectory {}",
            controller.n_joints(),
            traj.n_joints()
        )));
    }
    // a continuous-time controller is not sampled: its dt does not enter
    if let Some(cdt) = controller.dt().filter(|_| !spec.continuous) {
        if (cdt - dt).abs() > 1e-12 * dt {
            return Err(Error::InvalidValue(format!(
                "the controller samples at dt = {cdt}, the simulation at dt = {dt}"
            )));
        }
    }
    if !(spec.t_final.is_finite() && spec.t_final > 0.0) {
        return Err(Error::InvalidValue(format!(
            "t_final must be finite and > 0, got {}",
            spec.t_final
        )));
    }
    let steps = (spec.t_final / dt).round();
    if steps > 1e8 {
        return Err(Error::InvalidValue(format!(
            "t_final / dt = {steps:e} steps is too many"
        )));
    }
    if steps < 1.0 {
        return Err(Error::InvalidValue(format!(
            "t_final = {} is shorter than one sample (dt = {dt})",
            spec.t_final
        )));
    }
    spec.disturbance.validate(n)?;
    spec.integrator.validate()?;
    if spec.integrator == Integrator::Exact {
        return Err(Error::InvalidValue(
            "exact stepping needs an LTI system and a robot's dynamics are nonlinear: use rk4 or semi_implicit_euler".into(),
        ));
    }
    if spec.continuous {
        if !matches!(spec.integrator, Integrator::Rk4 { .. }) {
            return Err(Error::InvalidValue(
                "a continuous-time controller is integrated with the robot by RK4: use integrator='rk4'".into(),
            ));
        }
        if spec.torque_limit.is_some() {
            return Err(Error::InvalidValue(
                "a torque limit with a continuous-time controller is not modelled (the DOB's anti-windup is sampled): run it sampled".into(),
            ));
        }
    }
    if let Some(l) = &spec.torque_limit {
        if l.len() != n {
            return Err(Error::Dimension(format!(
                "torque_limit has {} entries, the robot has {n} joints",
                l.len()
            )));
        }
        positive("torque_limit", l)?;
    }
    let (q0, qd0) = match &spec.start {
        Some((q0, qd0)) => {
            robot.check("q0", q0)?;
            robot.check("qd0", qd0)?;
            (q0.clone(), qd0.clone())
        }
        None => {
            let (q0, qd0, _) = traj.eval(0.0);
            (q0, qd0)
        }
    };
    Ok(Start {
        steps: steps as usize,
        q0,
        qd0,
    })
}

/// An `(n_joints, N)` output per run and recorded signal: refuse what cannot be allocated
/// instead of aborting.
fn check_output_size(runs: usize, n: usize, steps: usize, record: &[bool; 5]) -> Result<()> {
    let signals = record.iter().filter(|r| **r).count();
    let bytes = runs as f64 * steps as f64 * (signals * n) as f64 * 8.0;
    if bytes > 16e9 {
        return Err(Error::InvalidValue(format!(
            "{runs} run(s) of {steps} steps of {n} joints need {:.1} GB of output; shorten the runs or use a larger dt",
            bytes / 1e9
        )));
    }
    Ok(())
}

/// Runs a copy of `controller` on `robot` along `traj` with sampling time `dt`, ended early
/// with `Interrupted` when `stop` is set (looked at every [`Stop::EVERY`] steps). The inner
/// loop allocates nothing for the two-link arm (a serial chain's dynamics allocate).
pub fn run(
    robot: &Robot,
    controller: &Controller,
    traj: &Trajectory,
    dt: f64,
    spec: &RunSpec,
    stop: &Stop,
) -> Result<TrackingRun> {
    run_final(robot, controller, traj, dt, spec, stop).map(|(out, _)| out)
}

/// [`run`], and the controller as the run left it (its state after the last sample: an
/// adaptive controller's estimate, a DOB's filter state). A run resets the controller it is
/// given first (an adaptive one to its model's parameters): to go on from this state, step it.
pub fn run_final(
    robot: &Robot,
    controller: &Controller,
    traj: &Trajectory,
    dt: f64,
    spec: &RunSpec,
    stop: &Stop,
) -> Result<(TrackingRun, Controller)> {
    run_single(robot, controller, (traj, dt, spec, stop), true)
}

/// One run into a fresh output; `lanes` as for [`run_into`].
fn run_single(
    robot: &Robot,
    controller: &Controller,
    (traj, dt, spec, stop): (&Trajectory, f64, &RunSpec, &Stop),
    lanes: bool,
) -> Result<(TrackingRun, Controller)> {
    let start = prepare(robot, controller, traj, dt, spec)?;
    let n = robot.n_joints();
    check_output_size(1, n, start.steps, &spec.record)?;
    let mut out = TrackingRun::alloc(1, n, start.steps, dt, &spec.record)?;
    let block = out.blocks(&spec.record).pop().expect("one block");
    let input = RunInput {
        traj,
        dt,
        spec,
        start: &start,
        stop,
    };
    let last = run_into(robot, controller, input, block, lanes)?;
    // SAFETY: the run returned Ok, so it wrote its whole block
    unsafe { out.set_written(&spec.record) };
    Ok((out, last))
}

/// [`run`] by the general engine only (never the [`lanes`] kernel): for the tests that
/// compare the two.
#[cfg(test)]
pub(crate) fn run_general(
    robot: &Robot,
    controller: &Controller,
    traj: &Trajectory,
    dt: f64,
    spec: &RunSpec,
) -> Result<TrackingRun> {
    run_single(robot, controller, (traj, dt, spec, &Stop::default()), false).map(|(out, _)| out)
}

/// Many runs in parallel (rayon), all with the same joint count and number of samples, their
/// outputs stacked (`runs = jobs.len()`). Each run is sequential and writes its own block, so
/// the results do not depend on the number of threads. With [`OnError::Raise`] the first
/// failing run's error names it; with [`OnError::Nan`] a failing run's block is NaN and the
/// failures come back with the result.
pub fn run_batch(
    jobs: &[(&Robot, &Controller, &Trajectory, f64, &RunSpec)],
    threads: Option<usize>,
    stop: &Stop,
    on_error: OnError,
) -> Result<(TrackingRun, Failures)> {
    let batch = prepare_batch(jobs)?;
    let (runs, n, steps, dt, record) = (jobs.len(), batch.n, batch.steps, batch.dt, batch.record);
    check_output_size(runs, n, steps, &record)?;
    let mut out = TrackingRun::alloc(runs, n, steps, dt, &record)?;
    let failures = run_blocks(
        jobs,
        &batch.starts,
        out.blocks(&record),
        threads,
        stop,
        on_error,
    )?;
    // SAFETY: every run either returned Ok, and so wrote its whole block, or failed and had
    // its block filled with NaN by run_blocks (OnError::Nan); with Raise a failure returned.
    unsafe { out.set_written(&record) };
    Ok((out, failures))
}

/// [`run_batch`] into caller-owned arrays (in the order of [`SIGNALS`]; each `(n_runs,
/// n_joints, N)` flat for a recorded signal, empty for the others), e.g. arrays reused from
/// one batch to the next: their memory is already mapped, so no page is faulted in.
/// Returns the sample times. On an error the arrays hold the runs' partial results.
pub fn run_batch_into(
    jobs: &[(&Robot, &Controller, &Trajectory, f64, &RunSpec)],
    threads: Option<usize>,
    out: [&mut [f64]; 5],
    stop: &Stop,
    on_error: OnError,
) -> Result<(Vec<f64>, Failures)> {
    let batch = prepare_batch(jobs)?;
    let len = jobs.len() * batch.n * batch.steps;
    for (s, v) in out.iter().enumerate() {
        let want = if batch.record[s] { len } else { 0 };
        if v.len() != want {
            return Err(Error::Dimension(format!(
                "the output for {} has {} entries, the batch writes {want} ({} runs x {} joints x {} samples{})",
                SIGNALS[s],
                v.len(),
                jobs.len(),
                batch.n,
                batch.steps,
                if batch.record[s] { "" } else { ": not recorded" }
            )));
        }
    }
    // SAFETY: `MaybeUninit<f64>` has the layout of `f64`, and the runs only ever write
    // initialised values through these views (`MaybeUninit::write`), so the caller's arrays
    // stay initialised.
    let fields = out.map(|v| unsafe { &mut *(v as *mut [f64] as *mut [MaybeUninit<f64>]) });
    let failures = run_blocks(
        jobs,
        &batch.starts,
        split_blocks(fields, jobs.len(), batch.n * batch.steps),
        threads,
        stop,
        on_error,
    )?;
    Ok((
        (0..batch.steps).map(|k| k as f64 * batch.dt).collect(),
        failures,
    ))
}

/// A checked batch: the runs' starts and what they share.
struct Batch {
    starts: Vec<Start>,
    n: usize,
    steps: usize,
    dt: f64,
    record: [bool; 5],
}

/// Checks every run of a batch and that they can be stacked.
fn prepare_batch(jobs: &[(&Robot, &Controller, &Trajectory, f64, &RunSpec)]) -> Result<Batch> {
    let Some(&(robot0, _, _, dt0, spec0)) = jobs.first() else {
        return Err(Error::Dimension("a batch needs at least one run".into()));
    };
    let mut starts = Vec::with_capacity(jobs.len());
    for (i, &(r, c, tr, dt, s)) in jobs.iter().enumerate() {
        let ctx = |e: Error| e.context(&format!("run {i}"));
        let start = prepare(r, c, tr, dt, s).map_err(ctx)?;
        let steps = start.steps;
        if let Some(steps0) = starts.first().map(|s: &Start| s.steps) {
            if r.n_joints() != robot0.n_joints() || steps != steps0 || dt != dt0 {
                return Err(ctx(Error::Dimension(format!(
                    "the runs of a batch share the joint count, dt and the number of samples: {} joints, dt = {dt}, {steps} samples against run 0's {}, {dt0}, {steps0}",
                    r.n_joints(),
                    robot0.n_joints(),
                ))));
            }
        }
        if s.record != spec0.record {
            return Err(ctx(Error::InvalidValue(
                "the runs of a batch record the same signals".into(),
            )));
        }
        starts.push(start);
    }
    let steps = starts[0].steps;
    Ok(Batch {
        starts,
        n: robot0.n_joints(),
        steps,
        dt: dt0,
        record: spec0.record,
    })
}

/// The runs of a checked batch into their blocks, in parallel: consecutive runs of one
/// [`lanes`] shape eight at a time in SIMD lanes, the others one by one.
fn run_blocks(
    jobs: &[(&Robot, &Controller, &Trajectory, f64, &RunSpec)],
    starts: &[Start],
    blocks: Vec<Block<'_>>,
    threads: Option<usize>,
    stop: &Stop,
    on_error: OnError,
) -> Result<Failures> {
    use rayon::prelude::*;
    let pool = crate::exec::thread_pool(threads)?;
    let plans: Vec<Option<lanes::Plan>> = jobs
        .iter()
        .map(|&(r, c, traj, _, spec)| lanes::plan(r, c, traj, spec))
        .collect();
    // units of consecutive runs: up to eight of one shape, or one run the kernel does not take;
    // fewer per group when eight would leave threads idle (lanes are independent: the numbers
    // do not depend on the grouping)
    let group = jobs.len().div_ceil(pool.current_num_threads()).clamp(1, 8);
    let mut units: Vec<(usize, Vec<Block<'_>>)> = Vec::new();
    for (i, block) in blocks.into_iter().enumerate() {
        let joins = units.last().is_some_and(|(first, unit)| {
            unit.len() < group
                && match (&plans[*first], &plans[i]) {
                    (Some(a), Some(b)) => a.shape == b.shape,
                    _ => false,
                }
        });
        match units.last_mut() {
            Some((_, unit)) if joins => unit.push(block),
            _ => units.push((i, vec![block])),
        }
    }
    let results: Vec<Vec<Result<()>>> = pool.install(|| {
        units
            .into_par_iter()
            .map(|(first, mut unit)| {
                let runs = first..first + unit.len();
                let results: Vec<Result<()>> = match &plans[first] {
                    Some(_) => {
                        let group: Vec<&lanes::Plan> = runs
                            .clone()
                            .map(|i| plans[i].as_ref().expect("one shape"))
                            .collect();
                        let at: Vec<(&[f64], &[f64])> = runs
                            .clone()
                            .map(|i| (&starts[i].q0[..], &starts[i].qd0[..]))
                            .collect();
                        let mut outs: Vec<lanes::Out<'_>> = unit
                            .iter_mut()
                            .map(|b| b.each_mut().map(|s| &mut **s))
                            .collect();
                        let (steps, dt) = (starts[first].steps, jobs[first].3);
                        let done = if group.len() == 1 {
                            lanes::run_group_dispatched::<f64>(
                                &group, &at, steps, dt, stop, &mut outs,
                            )
                        } else {
                            lanes::run_group_dispatched::<lanes::X8>(
                                &group, &at, steps, dt, stop, &mut outs,
                            )
                        };
                        done.into_iter().map(|r| r.map(|_| ())).collect()
                    }
                    None => {
                        let (r, c, traj, dt, spec) = jobs[first];
                        let input = RunInput {
                            traj,
                            dt,
                            spec,
                            start: &starts[first],
                            stop,
                        };
                        let block = unit[0].each_mut().map(|s| &mut **s);
                        vec![run_into(r, c, input, block, true).map(|_| ())]
                    }
                };
                for (result, block) in results.iter().zip(&mut unit) {
                    let failed = matches!(result, Err(e) if !matches!(e, Error::Interrupted(_)));
                    if failed && on_error == OnError::Nan {
                        // the run's partial block is replaced whole: a failed run is all NaN
                        // (not on a cancellation, which fails the whole batch: no page is
                        // touched)
                        for s in block.iter_mut() {
                            for x in s.iter_mut() {
                                x.write(f64::NAN);
                            }
                        }
                    }
                }
                results
            })
            .collect()
    });
    Ok(sort_failures(results.into_iter().flatten().collect(), on_error)?.1)
}

/// One checked run into its block; returns the controller as the run left it. `lanes`: a run
/// of the [`lanes`] kernel's form takes it (`false` only for the tests that compare the two).
fn run_into(
    robot: &Robot,
    controller: &Controller,
    input: RunInput<'_>,
    out: Block<'_>,
    lanes: bool,
) -> Result<Controller> {
    let start = input.start;
    let mut ctl = controller.clone();
    ctl.reset(&start.q0, &start.qd0);
    if input.spec.continuous {
        return continuous_into(robot, input, &mut ctl, out).map(|()| ctl);
    }
    if let Some(plan) = lanes::plan(robot, controller, input.traj, input.spec).filter(|_| lanes) {
        // the kernel a batch runs in SIMD lanes, in one lane: a batch is its single runs
        let mut outs = [out];
        let starts = [(&start.q0[..], &start.qd0[..])];
        let done = lanes::run_group_dispatched::<f64>(
            &[&plan],
            &starts,
            start.steps,
            input.dt,
            input.stop,
            &mut outs,
        );
        let last = done.into_iter().next().expect("one run")?;
        last.apply(&mut ctl);
        return Ok(ctl);
    }
    let done = match robot {
        // fixed-size joint vectors: the step unrolls over the two joints (the inner loop)
        Robot::TwoLink(arm) => simulate_into::<[f64; 2], _>(
            input,
            &mut ctl,
            out,
            #[inline(always)]
            |q, qd, tau, a| {
                let (q, qd, tau) = ([q[0], q[1]], [qd[0], qd[1]], [tau[0], tau[1]]);
                a.copy_from_slice(&arm.forward_dynamics(q, qd, tau));
                Ok(())
            },
        ),
        Robot::Chain(_) => simulate_into::<Vec<f64>, _>(input, &mut ctl, out, |q, qd, tau, a| {
            robot.forward_dynamics_into(q, qd, tau, a)
        }),
    };
    done.map(|()| ctl)
}

/// Sample `k` of the recorded signals (`rec`) into a run's block: `q`, `qd` from the state
/// `x = (q, qd, ...)`, the torque `u`, `e = q - q_d` and `d_hat`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn record(
    out: &mut Block<'_>,
    rec: [bool; 5],
    k: usize,
    steps: usize,
    x: &[f64],
    u: &[f64],
    q_d: &[f64],
    d_hat: &[f64],
) {
    let n = u.len();
    for i in 0..n {
        let j = i * steps + k;
        let [oq, oqd, otau, oe, odh] = out;
        if rec[0] {
            oq[j].write(x[i]);
        }
        if rec[1] {
            oqd[j].write(x[n + i]);
        }
        if rec[2] {
            otau[j].write(u[i]);
        }
        if rec[3] {
            oe[j].write(x[i] - q_d[i]);
        }
        if rec[4] {
            odh[j].write(d_hat[i]);
        }
    }
}

/// A checked run's inputs, for the stepping loop.
#[derive(Clone, Copy)]
struct RunInput<'a> {
    traj: &'a Trajectory,
    dt: f64,
    spec: &'a RunSpec,
    start: &'a Start,
    stop: &'a Stop,
}

/// The loop of [`run`] on validated input, `fd(q, qd, tau, qdd)` the robot's forward dynamics.
#[inline(always)]
fn simulate_into<V, F>(
    input: RunInput<'_>,
    ctl: &mut Controller,
    mut out: Block<'_>,
    fd: F,
) -> Result<()>
where
    V: JointVec,
    F: Fn(&[f64], &[f64], &[f64], &mut [f64]) -> Result<()>,
{
    let RunInput {
        traj,
        dt,
        spec,
        start,
        stop,
    } = input;
    let (steps, q0, qd0) = (start.steps, &start.q0[..], &start.qd0[..]);
    let rec = out.each_ref().map(|b| !b.is_empty());
    // every recorded block is written in full below (what `set_written` relies on)
    for b in &out {
        assert!(
            b.is_empty() || b.len() == q0.len() * steps,
            "block of the wrong size"
        );
    }
    // the state (q, qd), stacked as the integrator steps it
    let n = q0.len();
    let mut x = V::State::zeros(2 * n);
    x.as_mut()[..n].copy_from_slice(q0);
    x.as_mut()[n..].copy_from_slice(qd0);
    // a compile-time constant for fixed-size vectors
    let n = x.as_ref().len() / 2;
    let z = || V::zeros(n);
    let (mut q_d, mut qd_d, mut qdd_d) = (z(), z(), z());
    let (mut u, mut u_lim, mut tr, mut dh) = (z(), z(), z(), z());
    let mut stages = Mechanical::<V>::new(n);
    let disturbed = !(spec.disturbance.constant.is_empty()
        && spec.disturbance.coulomb.is_empty()
        && spec.disturbance.viscous.is_empty());
    for k in 0..steps {
        stop.check(k)?;
        let tk = k as f64 * dt;
        traj.eval_into(tk, q_d.as_mut(), qd_d.as_mut(), qdd_d.as_mut());
        let desired = (q_d.as_ref(), qd_d.as_ref(), qdd_d.as_ref());
        let (qr, qdr) = x.as_ref().split_at(n);
        ctl.step_into(
            Sample {
                q: qr,
                qd: qdr,
                desired,
            },
            u.as_mut(),
        )?;
        if let Some(l) = &spec.torque_limit {
            for i in 0..n {
                u_lim[i] = u[i].clamp(-l[i], l[i]);
            }
            ctl.applied(u.as_ref(), u_lim.as_ref(), dh.as_mut());
            u.as_mut().copy_from_slice(u_lim.as_ref());
        }
        ctl.d_hat_into(dh.as_mut());
        record(
            &mut out,
            rec,
            k,
            steps,
            x.as_ref(),
            u.as_ref(),
            q_d.as_ref(),
            dh.as_ref(),
        );
        // the command is held over the step; friction follows the stage velocity
        // (inlined at the four stages: the two-link arm's dynamics are a few dozen flops)
        #[rustfmt::skip]
        stages.step(spec.integrator, &mut x, dt, #[inline(always)] |q, v, a| {
            if !disturbed {
                return fd(q, v, u.as_ref(), a);
            }
            spec.disturbance.apply(u.as_ref(), v, tr.as_mut());
            fd(q, v, tr.as_ref(), a)
        })?;
        if (0..2 * n).any(|i| !x[i].is_finite() || x[i].abs() > 1e12) {
            return Err(Error::Numerical(format!(
                "the simulation diverged at step {} (t = {:e} s): |q| or |qd| left 1e12 or is not finite",
                k + 1,
                (k + 1) as f64 * dt
            )));
        }
    }
    Ok(())
}

/// The loop of [`run`] with the controller in continuous time ([`RunSpec::continuous`]): the
/// state `(q, qd, z)`, `z` the controller's, integrated by RK4 with the torque evaluated at
/// every stage. The records at `t_k` are the state and the controller's output there.
fn continuous_into(
    robot: &Robot,
    input: RunInput<'_>,
    ctl: &mut Controller,
    mut out: Block<'_>,
) -> Result<()> {
    let RunInput {
        traj,
        dt,
        spec,
        start,
        stop,
    } = input;
    let Integrator::Rk4 { substeps } = spec.integrator else {
        unreachable!("prepare refuses other integrators for continuous-time controllers")
    };
    let (steps, n, m) = (start.steps, start.q0.len(), ctl.n_states());
    let rec = out.each_ref().map(|b| !b.is_empty());
    for b in &out {
        assert!(
            b.is_empty() || b.len() == n * steps,
            "block of the wrong size"
        );
    }
    let mut x = vec![0.0; 2 * n + m];
    x[..n].copy_from_slice(&start.q0);
    x[n..2 * n].copy_from_slice(&start.qd0);
    ctl.init_state(&start.q0, &start.qd0, &mut x[2 * n..]);
    let mut rk = Rk4::<Vec<f64>>::new(2 * n + m);
    let (mut q_d, mut qd_d, mut qdd_d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut u, mut tr, mut dh, mut zdot) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; m]);
    let h = dt / substeps as f64;
    for k in 0..steps {
        stop.check(k)?;
        let tk = k as f64 * dt;
        traj.eval_into(tk, &mut q_d, &mut qd_d, &mut qdd_d);
        let (q, rest) = x.split_at(n);
        let (qd, z) = rest.split_at(n);
        let desired = (&q_d[..], &qd_d[..], &qdd_d[..]);
        ctl.rate_into(Sample { q, qd, desired }, z, &mut u, &mut zdot)?;
        ctl.d_hat_into(&mut dh);
        record(&mut out, rec, k, steps, &x, &u, &q_d, &dh);
        for sub in 0..substeps {
            let t0 = tk + sub as f64 * h;
            rk.step(&mut x, h, |xs, frac, dx| {
                traj.eval_into(t0 + frac * h, &mut q_d, &mut qd_d, &mut qdd_d);
                let (q, rest) = xs.split_at(n);
                let (qd, z) = rest.split_at(n);
                let desired = (&q_d[..], &qd_d[..], &qdd_d[..]);
                let (dq, rest) = dx.split_at_mut(n);
                let (dqd, dz) = rest.split_at_mut(n);
                ctl.rate_into(Sample { q, qd, desired }, z, &mut u, dz)?;
                dq.copy_from_slice(qd);
                spec.disturbance.apply(&u, qd, &mut tr);
                robot.forward_dynamics_into(q, qd, &tr, dqd)
            })?;
        }
        if x.iter().any(|v| !v.is_finite() || v.abs() > 1e12) {
            return Err(Error::Numerical(format!(
                "the simulation diverged at step {} (t = {:e} s): the state left 1e12 or is not finite",
                k + 1,
                (k + 1) as f64 * dt
            )));
        }
    }
    ctl.load_state(&x[n..2 * n], &x[2 * n..]);
    Ok(())
}
