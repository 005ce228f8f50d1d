//! Tests of the closed-loop robot engine ([`super::run`]), and the two-link arm and
//! trajectory the robot tests share.

use super::run::*;
use super::{Robot, Trajectory, TwoLinkArm};
use crate::error::Error;
use crate::exec::{OnError, Stop};
use crate::robot::control::*;

/// The two storage paths of [`run`]: the closed-form arm on fixed-size vectors and the same
/// arm as a serial chain (RNEA, composite rigid bodies, `Vec`s) give the same closed loop,
/// with friction, a load, an active torque limit and both integrators.
#[test]
fn fixed_size_and_chain_paths_agree() {
    let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
    let chain = Robot::Chain(arm.to_chain().unwrap());
    let arm = Robot::TwoLink(arm);
    let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
    let dt = 1e-3;
    let c = Controller::Dob(
        DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, dt).unwrap(),
    );
    for integrator in [Integrator::RK4, Integrator::SemiImplicitEuler] {
        let spec = RunSpec {
            t_final: 2.0,
            start: None,
            disturbance: Disturbance {
                constant: vec![0.3, -0.2],
                coulomb: vec![0.5, 0.2],
                viscous: vec![0.1, 0.05],
            },
            integrator,
            torque_limit: Some(vec![4.0, 1.5]),
            record: [true; 5],
            continuous: false,
        };
        let a = run(&arm, &c, &traj(), dt, &spec, &Stop::default()).unwrap();
        let b = run(&chain, &c, &traj(), dt, &spec, &Stop::default()).unwrap();
        let clipped = a
            .tau
            .iter()
            .filter(|t| t.abs() == 4.0 || t.abs() == 1.5)
            .count();
        assert!(clipped > 10, "the limit must act: {clipped}");
        let dev = |x: &[f64], y: &[f64]| {
            x.iter()
                .zip(y)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        for (name, x, y, tol) in [
            ("q", &a.q, &b.q, 1e-12),
            ("e", &a.e, &b.e, 1e-12),
            ("qd", &a.qd, &b.qd, 1e-10),
            ("tau", &a.tau, &b.tau, 1e-8),
            ("d_hat", &a.d_hat, &b.d_hat, 1e-8),
        ] {
            assert!(dev(x, y) < tol, "{integrator:?}: {name} {}", dev(x, y));
        }
    }
}

/// A batch writes each run's block: bit-identical to the single runs on any number of
/// threads; runs that cannot be stacked are refused naming the run.
#[test]
fn batch_blocks_are_the_single_runs() {
    let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
    let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
    let dt = 1e-3;
    let ctls: Vec<Controller> = [0.005, 0.01, 0.02]
        .iter()
        .map(|t| {
            Controller::Dob(
                DobTracking::new(vec![0.5, 0.1], vec![*t, 2.0 * t], gains.clone(), None, dt)
                    .unwrap(),
            )
        })
        .collect();
    let spec = RunSpec {
        t_final: 0.3,
        start: None,
        disturbance: Disturbance {
            coulomb: vec![0.4, 0.1],
            ..Disturbance::default()
        },
        integrator: Integrator::RK4,
        torque_limit: None,
        record: [true; 5],
        continuous: false,
    };
    let tr = traj();
    let jobs: Vec<_> = ctls.iter().map(|c| (&robot, c, &tr, dt, &spec)).collect();
    for threads in [1, 2] {
        let b = run_batch(&jobs, Some(threads), &Stop::default(), OnError::Raise)
            .unwrap()
            .0;
        assert_eq!((b.runs, b.n, b.t.len()), (3, 2, 300));
        for (r, c) in ctls.iter().enumerate() {
            let one = run(&robot, c, &tr, dt, &spec, &Stop::default()).unwrap();
            let block = |v: &[f64]| v[r * 600..(r + 1) * 600].to_vec();
            assert_eq!(block(&b.q), one.q);
            assert_eq!(block(&b.d_hat), one.d_hat);
            assert_eq!(b.t, one.t);
        }
    }
    // only the tracking errors: the same numbers, the other signals empty
    let e_only = RunSpec {
        record: [false, false, false, true, false],
        ..spec.clone()
    };
    let jobs_e: Vec<_> = ctls.iter().map(|c| (&robot, c, &tr, dt, &e_only)).collect();
    let (all, e) = (
        run_batch(&jobs, None, &Stop::default(), OnError::Raise)
            .unwrap()
            .0,
        run_batch(&jobs_e, None, &Stop::default(), OnError::Raise)
            .unwrap()
            .0,
    );
    assert_eq!(e.e, all.e);
    assert!(e.q.is_empty() && e.qd.is_empty() && e.tau.is_empty() && e.d_hat.is_empty());
    // into caller-owned arrays (reused, so filled with garbage first): the same numbers
    let mut bufs: Vec<Vec<f64>> = (0..5).map(|_| vec![f64::NAN; 3 * 600]).collect();
    let [q, qd, tau, e_, d_hat] = &mut bufs[..] else {
        unreachable!()
    };
    let t = run_batch_into(
        &jobs,
        Some(2),
        [q, qd, tau, e_, d_hat],
        &Stop::default(),
        OnError::Raise,
    )
    .unwrap()
    .0;
    assert_eq!(t, all.t);
    assert_eq!((&bufs[0], &bufs[3], &bufs[4]), (&all.q, &all.e, &all.d_hat));
    let mut short_buf = vec![0.0; 10];
    let [q, qd, tau, _, d_hat] = &mut bufs[..] else {
        unreachable!()
    };
    let wrong = run_batch_into(
        &jobs,
        None,
        [q, qd, tau, &mut short_buf, d_hat],
        &Stop::default(),
        OnError::Raise,
    );
    assert!(matches!(wrong, Err(Error::Dimension(m)) if m.contains("for e has 10 entries")));
    let mixed_record = [jobs[0], jobs_e[1]];
    assert!(
        matches!(run_batch(&mixed_record, None, &Stop::default(), OnError::Raise), Err(Error::InvalidValue(m)) if m.starts_with("run 1:"))
    );
    let short = RunSpec {
        t_final: 0.2,
        ..spec.clone()
    };
    let mixed = [jobs[0], (&robot, &ctls[1], &tr, dt, &short)];
    assert!(
        matches!(run_batch(&mixed, None, &Stop::default(), OnError::Raise), Err(Error::Dimension(m)) if m.starts_with("run 1:"))
    );
    assert!(matches!(
        run_batch(&[], None, &Stop::default(), OnError::Raise),
        Err(Error::Dimension(_))
    ));
}

/// The fast mode against the closed-form eigenvalue of the 2x2 `M^-1 D` (trace and
/// determinant), and its meaning: above 2 the sampled loop chatters, below it is clean.
/// With a model, `D = c + M_hat 2 zeta lam` against numpy-free 2x2 algebra as well.
#[test]
fn fast_mode_gain_closed_form_and_stability() {
    let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
    let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
    let dt = 1e-3;
    let q = [0.3, -0.5];
    let m = robot.mass_matrix(&q).unwrap();
    let (m11, m12, m22) = (m[(0, 0)], m[(0, 1)], m[(1, 1)]);
    let det_m = m11 * m22 - m12 * m12;
    let mut rms = Vec::new();
    for tau in [2e-3, 4e-3] {
        let c = Controller::Dob(
            DobTracking::new(vec![0.5, 0.1], vec![tau; 2], gains.clone(), None, dt).unwrap(),
        );
        let Controller::Dob(dob) = &c else {
            unreachable!()
        };
        // D = c + Mbar 2 zeta lam per joint (no model): the DOB's and the law's velocity gains
        let d = |i: usize| (dob.kv[i] + dob.mbar[i] * 2.0 * 0.9 * [20.0, 25.0][i]) * dt;
        let (d1, d2) = (d(0), d(1));
        let (tr, det) = ((m22 * d1 + m11 * d2) / det_m, d1 * d2 / det_m);
        let expected = 0.5 * (tr + (tr * tr - 4.0 * det).sqrt());
        let mu = c.fast_mode_gain(&robot, &q).unwrap().unwrap();
        assert!(
            (mu - expected).abs() < 1e-12 * expected,
            "{mu} vs {expected}"
        );
        let spec = RunSpec {
            t_final: 2.0,
            start: None,
            disturbance: Disturbance::default(),
            integrator: Integrator::RK4,
            torque_limit: None,
            record: [false, false, true, false, false],
            continuous: false,
        };
        let tau_max = run(&robot, &c, &traj(), dt, &spec, &Stop::default())
            .unwrap()
            .tau
            .iter()
            .fold(0.0_f64, |a, t| a.max(t.abs()));
        rms.push((mu, tau_max));
    }
    // 2 ms: mu > 2, the torque chatters to 1e5 N m; 4 ms: mu < 2, about 11 N m
    assert!(rms[0].0 > 2.0 && rms[0].1 > 1e3, "{rms:?}");
    assert!(rms[1].0 < 2.0 && rms[1].1 < 20.0, "{rms:?}");
    // with the exact model M_ff = M: dt M^-1 (K + M G) = dt (M^-1 K + G)
    let c = Controller::Dob(
        DobTracking::new(
            vec![0.5, 0.1],
            vec![4e-3; 2],
            gains,
            Some(robot.clone()),
            dt,
        )
        .unwrap(),
    );
    let Controller::Dob(dob) = &c else {
        unreachable!()
    };
    let (k1, k2, g1, g2) = (dob.kv[0], dob.kv[1], 2.0 * 0.9 * 20.0, 2.0 * 0.9 * 25.0);
    let a = [
        [dt * (m22 * k1 / det_m + g1), -dt * m12 * k2 / det_m],
        [-dt * m12 * k1 / det_m, dt * (m11 * k2 / det_m + g2)],
    ];
    let (tr, det) = (a[0][0] + a[1][1], a[0][0] * a[1][1] - a[0][1] * a[1][0]);
    let disc = tr * tr - 4.0 * det;
    assert!(disc > 0.0);
    let expected = 0.5 * (tr + disc.sqrt());
    let mu = c.fast_mode_gain(&robot, &q).unwrap().unwrap();
    assert!(
        (mu - expected).abs() < 1e-12 * expected,
        "{mu} vs {expected}"
    );
    let pd = Controller::Pd(Pd::new(vec![1.0; 2], vec![1.0; 2], None).unwrap());
    assert_eq!(pd.fast_mode_gain(&robot, &q).unwrap(), None);
}

/// One closed-loop RK4 step with friction against an explicit reference step: the
/// command held, Coulomb + viscous friction and the load evaluated at each stage's
/// velocity (the two-link arm's closed form called directly).
#[test]
fn friction_follows_the_stage_velocity() {
    let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
    let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
    let dt = 1e-3;
    let c = Controller::Dob(
        DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, dt).unwrap(),
    );
    // joint 2 starts at rest: its Coulomb sign is decided by the stage velocities
    let (q0, qd0) = (vec![0.3, -0.2], vec![0.8, 0.0]);
    let (load, coulomb, viscous) = ([0.3, -0.2], [0.5, 0.4], [0.1, 0.05]);
    let spec = RunSpec {
        t_final: 2.0 * dt,
        start: Some((q0.clone(), qd0.clone())),
        disturbance: Disturbance {
            constant: load.to_vec(),
            coulomb: coulomb.to_vec(),
            viscous: viscous.to_vec(),
        },
        integrator: Integrator::RK4,
        torque_limit: None,
        record: [true; 5],
        continuous: false,
    };
    let out = run(
        &Robot::TwoLink(arm),
        &c,
        &traj(),
        dt,
        &spec,
        &Stop::default(),
    )
    .unwrap();
    let u = [out.tau[0], out.tau[2]]; // the command of step 0 (joint-major, N = 2)
    let f = |q: [f64; 2], v: [f64; 2]| {
        let t = [0, 1].map(|i| {
            let sign = if v[i] > 0.0 {
                1.0
            } else if v[i] < 0.0 {
                -1.0
            } else {
                0.0
            };
            u[i] - load[i] - coulomb[i] * sign - viscous[i] * v[i]
        });
        arm.forward_dynamics(q, v, t)
    };
    let add = |x: [f64; 2], y: [f64; 2], h: f64| [x[0] + h * y[0], x[1] + h * y[1]];
    let (q, v) = ([q0[0], q0[1]], [qd0[0], qd0[1]]);
    let k1 = f(q, v);
    let (q2, v2) = (add(q, v, dt / 2.0), add(v, k1, dt / 2.0));
    let k2 = f(q2, v2);
    let (q3, v3) = (add(q, v2, dt / 2.0), add(v, k2, dt / 2.0));
    let k3 = f(q3, v3);
    let (q4, v4) = (add(q, v3, dt), add(v, k3, dt));
    let k4 = f(q4, v4);
    for i in 0..2 {
        let q1 = q[i] + dt / 6.0 * (v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
        let v1 = v[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        assert!((out.q[2 * i + 1] - q1).abs() < 1e-15, "q[{i}]");
        assert!((out.qd[2 * i + 1] - v1).abs() < 1e-13, "qd[{i}]");
    }
    // with friction at the start velocity instead, joint 2 would differ visibly
    assert!(k2[1] != f(q2, v)[1]);
}

#[test]
fn dt_bound_and_dimensions() {
    let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
    let e = DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.002], gains.clone(), None, 5e-3);
    assert!(matches!(e, Err(Error::InvalidValue(m)) if m.contains("tau[1]")));
    let c = Controller::Dob(
        DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, 1e-3).unwrap(),
    );
    let tr = Trajectory::sinusoid(vec![0.0; 3], vec![0.1; 3], vec![1.0; 3], vec![0.0; 3]).unwrap();
    let spec = plain_spec(1.0);
    let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
    assert!(matches!(
        run(&robot, &c, &tr, 1e-3, &spec, &Stop::default()),
        Err(Error::Dimension(_))
    ));
}

/// A set stop flag ends a single run and every run of a batch with `Interrupted`, at the
/// first look (step 0).
#[test]
fn a_set_stop_flag_ends_robot_runs() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
    let dt = 1e-3;
    let c = Controller::Dob(
        DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, dt).unwrap(),
    );
    let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
    let spec = plain_spec(1.0);
    let stop = Stop::new(Arc::new(AtomicBool::new(true)));
    let tr = traj();
    assert!(matches!(
        run(&robot, &c, &tr, dt, &spec, &stop),
        Err(Error::Interrupted(_))
    ));
    let jobs = [(&robot, &c, &tr, dt, &spec); 3];
    assert!(matches!(
        run_batch(&jobs, Some(2), &stop, OnError::Raise),
        Err(Error::Interrupted(_))
    ));
    assert!(run(&robot, &c, &tr, dt, &spec, &Stop::default()).is_ok());
}

/// A run of `t_final` from the trajectory's start: no disturbance, no limit, RK4, every
/// signal recorded.
fn plain_spec(t_final: f64) -> RunSpec {
    RunSpec {
        t_final,
        start: None,
        disturbance: Disturbance::default(),
        integrator: Integrator::RK4,
        torque_limit: None,
        record: [true; 5],
        continuous: false,
    }
}

/// Section 4 in continuous time: with the exact model and a start off the trajectory
/// (`e(0) = e0`, `e_dot(0) = 0`), the DOB keeps `e_v = qd - qd_r = 0` (from `M e_v' + (C +
/// K) e_v = 0`, `e_v(0) = 0`), so `qdd = u_a` and `e'' + 2 zeta lam e' + lam^2 e = 0` holds
/// exactly: the closed-form damped oscillation. The sampled controller converges to it at
/// O(dt).
#[test]
fn continuous_controller_is_the_paper_analysis_and_the_sampled_converges_at_order_dt() {
    let robot = arm([1.3, 0.8], [0.3, 0.2], [0.04, 0.02]);
    let (zeta, lam) = (0.7, 20.0);
    let gains = Tracking::new(vec![zeta; 2], vec![lam; 2]).unwrap();
    let tr = traj();
    let (qd0, vd0, _) = tr.eval(0.0);
    let e0 = [0.05, -0.03];
    let start = Some((vec![qd0[0] + e0[0], qd0[1] + e0[1]], vd0));
    let wd = lam * (1.0f64 - zeta * zeta).sqrt();
    let closed = |t: f64, i: usize| {
        e0[i] * (-zeta * lam * t).exp() * ((wd * t).cos() + zeta * lam / wd * (wd * t).sin())
    };
    let worst = |dt: f64, continuous: bool| {
        let c = Controller::Dob(
            DobTracking::new(
                vec![0.5, 0.1],
                vec![0.01, 0.02],
                gains.clone(),
                Some(robot.clone()),
                dt,
            )
            .unwrap(),
        );
        let spec = RunSpec {
            t_final: 0.4,
            start: start.clone(),
            disturbance: Disturbance::default(),
            integrator: Integrator::RK4,
            torque_limit: None,
            record: [false, false, false, true, false],
            continuous,
        };
        let r = run(&robot, &c, &tr, dt, &spec, &Stop::default()).unwrap();
        let steps = r.t.len();
        (0..2)
            .flat_map(|i| (0..steps).map(move |k| (i, k)))
            .map(|(i, k)| (r.e[i * steps + k] - closed(r.t[k], i)).abs())
            .fold(0.0f64, f64::max)
    };
    // continuous: the RK4 error only (O(dt^4))
    let c = worst(1e-3, true);
    assert!(c < 1e-9, "continuous {c:e}");
    // sampled: first order in dt
    let (a, b, d) = (worst(4e-3, false), worst(2e-3, false), worst(1e-3, false));
    assert!(a > 1e-5, "{a:e}");
    for (big, small) in [(a, b), (b, d)] {
        let ratio = big / small;
        assert!(
            (1.8..2.2).contains(&ratio),
            "ratio {ratio}: {a:e} {b:e} {d:e}"
        );
    }
}

pub(crate) fn arm(m: [f64; 2], lc: [f64; 2], i: [f64; 2]) -> Robot {
    Robot::TwoLink(TwoLinkArm::new(m, [0.6, 0.45], lc, i, 9.81).unwrap())
}

pub(crate) fn traj() -> Trajectory {
    Trajectory::sinusoid(
        vec![0.2, -0.4],
        vec![0.5, 0.3],
        vec![2.0, 3.0],
        vec![0.0, 0.5],
    )
    .unwrap()
}
