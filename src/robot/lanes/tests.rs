use std::mem::MaybeUninit;

use super::lane::X4;
use super::*;
use crate::exec::OnError;
use crate::ode::Integrator;
use crate::robot::control::{Controller, Tracking};
use crate::robot::control::{DobTracking, Passivity};
use crate::robot::model::Robot;
use crate::robot::run::RunSpec;
use crate::robot::run::{run, run_batch, run_general, Disturbance};
use crate::robot::trajectory::Trajectory;
use crate::robot::TwoLinkArm;

/// The distance of `a` from `b` in units in the last place of `b`.
fn ulps(a: f64, b: f64) -> f64 {
    if a == b {
        return 0.0;
    }
    let ulp = if b == 0.0 {
        f64::MIN_POSITIVE
    } else {
        (b.abs().next_up() - b.abs()).max(f64::MIN_POSITIVE)
    };
    (a - b).abs() / ulp
}

#[test]
fn sincos_is_within_two_ulp_of_libm_and_the_same_in_every_lane() {
    let mut x = 0.123_f64;
    let mut worst: f64 = 0.0;
    let mut values: Vec<f64> = (0..200_000)
        .map(|k| -20.0 + 40.0 * k as f64 / 200_000.0)
        .collect();
    // large arguments up to the reduction limit, multiples of pi/2 and their neighbours
    for _ in 0..50_000 {
        x = (x * 7919.0 + 0.618).fract();
        values.push((x - 0.5) * 2e6);
    }
    for k in -1000..1000 {
        let m = k as f64 * std::f64::consts::FRAC_PI_2;
        values.extend([m, m.next_up(), m.next_down()]);
    }
    for &v in &values {
        let (s, c) = sincos(v);
        let (ls, lc) = libm::sincos(v);
        // within 2 ulp of the value, or below 1/4 of 2 ulp of 1/4 (1.1e-16): the absolute
        // error is what a zero of sin or cos keeps small
        let err = |a: f64, b: f64| ulps(a, b).min(ulps(a - b + 0.25, 0.25));
        worst = worst.max(err(s, ls)).max(err(c, lc));
        let lane = X4([v, -v, v * 0.5, 1.0]);
        let (s4, c4) = sincos(lane);
        assert_eq!(
            (s4.0[0].to_bits(), c4.0[0].to_bits()),
            (s.to_bits(), c.to_bits()),
            "{v}"
        );
    }
    assert!(worst <= 2.0, "{worst} ulp");
    eprintln!("sincos: within {worst} ulp of libm");
    // beyond the limit, zero's sign, NaN and infinity
    assert_eq!(sincos(3e6), libm::sincos(3e6));
    assert!(sincos(-0.0).0.is_sign_negative() && sincos(-0.0).1 == 1.0);
    assert!(sincos(f64::NAN).0.is_nan() && sincos(f64::INFINITY).1.is_nan());
}

fn arm(m2: f64) -> Robot {
    Robot::TwoLink(TwoLinkArm::new([1.3, m2], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap())
}

fn spec(integrator: Integrator, limit: bool, record: [bool; 5]) -> RunSpec {
    RunSpec {
        t_final: 0.5,
        start: None,
        disturbance: Disturbance {
            constant: vec![0.3, -0.2],
            coulomb: vec![0.4, 0.1],
            viscous: vec![0.1, 0.05],
        },
        integrator,
        torque_limit: limit.then(|| vec![6.0, 1.5]),
        record,
        continuous: false,
    }
}

/// Every form the kernel takes, one controller each.
fn controllers(dt: f64) -> Vec<Controller> {
    let gains = Tracking::new(vec![0.9, 0.7], vec![20.0, 25.0]).unwrap();
    let model = Some(arm(0.9));
    vec![
        Controller::Dob(
            DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains.clone(), None, dt).unwrap(),
        ),
        Controller::Dob(
            DobTracking::new(
                vec![0.5, 0.1],
                vec![0.01, 0.02],
                gains.clone(),
                model.clone(),
                dt,
            )
            .unwrap(),
        ),
        Controller::Passivity(
            Passivity::new(vec![5.0, 1.0], gains.clone(), None, vec![0.5, 0.1], dt).unwrap(),
        ),
        Controller::Passivity(
            Passivity::new(vec![5.0, 1.0], gains, model, vec![0.5, 0.1], dt).unwrap(),
        ),
    ]
}

fn trajectories() -> Vec<Trajectory> {
    vec![
        Trajectory::sinusoid(
            vec![0.2, -0.4],
            vec![0.5, 0.3],
            vec![2.0, 3.0],
            vec![0.0, 0.5],
        )
        .unwrap(),
        Trajectory::quintic(vec![0.1, -0.3], vec![0.9, 0.4], 0.05, 0.4).unwrap(),
    ]
}

#[test]
fn the_kernel_is_the_general_engine_to_rounding() {
    // the same closed loop by the general engine (libm's sines): 1e-12 rad over the run
    let dt = 1e-3;
    let robot = arm(0.8);
    for c in controllers(dt) {
        assert!(plan(
            &robot,
            &c,
            &trajectories()[0],
            &spec(Integrator::RK4, false, [true; 5])
        )
        .is_some());
        for tr in trajectories() {
            for integrator in [
                Integrator::RK4,
                Integrator::SemiImplicitEuler,
                Integrator::Rk4 { substeps: 3 },
            ] {
                for limit in [false, true] {
                    let sp = spec(integrator, limit, [true; 5]);
                    let a = run(&robot, &c, &tr, dt, &sp, &Stop::default()).unwrap();
                    let b = run_general(&robot, &c, &tr, dt, &sp).unwrap();
                    let dev = |x: &[f64], y: &[f64]| {
                        x.iter()
                            .zip(y)
                            .map(|(x, y)| (x - y).abs())
                            .fold(0.0, f64::max)
                    };
                    assert!(
                        dev(&a.q, &b.q) < 1e-12,
                        "{c:?} {integrator:?} {limit}: q {:e}",
                        dev(&a.q, &b.q)
                    );
                    assert!(dev(&a.e, &b.e) < 1e-12);
                    assert!(dev(&a.tau, &b.tau) < 1e-8 && dev(&a.d_hat, &b.d_hat) < 1e-8);
                }
            }
        }
    }
}

#[test]
fn a_batch_in_lanes_is_its_single_runs_bit_for_bit() {
    // 11 runs: groups of four, three and one after a run the kernel does not take, mixed
    // forms (a new group starts where the shape changes), payloads differing per lane
    let dt = 1e-3;
    let ctls = controllers(dt);
    let trs = trajectories();
    let robots: Vec<Robot> = (0..11).map(|i| arm(0.6 + 0.05 * i as f64)).collect();
    let chain = Robot::Chain(
        TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81)
            .unwrap()
            .to_chain()
            .unwrap(),
    );
    let sp = spec(Integrator::RK4, true, [true; 5]);
    let jobs: Vec<(&Robot, &Controller, &Trajectory, f64, &RunSpec)> = (0..11)
        .map(|i| {
            let robot = if i == 4 { &chain } else { &robots[i] };
            let c = &ctls[if i < 7 { 0 } else { 3 }];
            (robot, c, &trs[usize::from(i >= 9)], dt, &sp)
        })
        .collect();
    for threads in [1, 2] {
        let (b, _) = run_batch(&jobs, Some(threads), &Stop::default(), OnError::Raise).unwrap();
        let size = 2 * b.t.len();
        for (i, &(r, c, tr, dt, sp)) in jobs.iter().enumerate() {
            let one = run(r, c, tr, dt, sp, &Stop::default()).unwrap();
            let block = |v: &[f64]| v[i * size..(i + 1) * size].to_vec();
            assert_eq!(block(&b.q), one.q, "run {i}");
            assert_eq!(block(&b.tau), one.tau, "run {i}");
            assert_eq!(block(&b.d_hat), one.d_hat, "run {i}");
        }
    }
}

#[test]
fn a_diverging_lane_fails_alone() {
    // lane 2 of a group of four has a DOB far too fast for its arm (fast mode about 600):
    // it diverges, the others are their single runs; with Raise the error names run 2
    let dt = 1e-3;
    let gains = Tracking::new(vec![0.9, 0.9], vec![20.0, 25.0]).unwrap();
    let ctl = |m1: f64, m2: f64, tau: f64| {
        let c = DobTracking::new(vec![m1, m2], vec![tau; 2], gains.clone(), None, dt);
        Controller::Dob(c.unwrap())
    };
    let ctls = [
        ctl(0.5, 0.1, 0.01),
        ctl(0.45, 0.1, 0.01),
        ctl(50.0, 50.0, 1e-3),
        ctl(0.4, 0.08, 0.02),
    ];
    let robot = arm(0.8);
    let tr = trajectories().remove(0);
    let sp = spec(Integrator::RK4, false, [false, false, false, true, false]);
    let jobs: Vec<_> = ctls.iter().map(|c| (&robot, c, &tr, dt, &sp)).collect();
    assert!(run(&robot, &ctls[2], &tr, dt, &sp, &Stop::default()).is_err());
    let (b, failures) = run_batch(&jobs, Some(1), &Stop::default(), OnError::Nan).unwrap();
    assert_eq!(
        failures.iter().map(|(i, _)| *i).collect::<Vec<_>>(),
        vec![2]
    );
    let size = 2 * b.t.len();
    for i in [0, 1, 3] {
        let one = run(&robot, &ctls[i], &tr, dt, &sp, &Stop::default()).unwrap();
        assert_eq!(b.e[i * size..(i + 1) * size], one.e[..]);
    }
    assert!(b.e[2 * size..3 * size].iter().all(|x| x.is_nan()));
    let err = run_batch(&jobs, Some(1), &Stop::default(), OnError::Raise).unwrap_err();
    assert!(err.to_string().contains("run 2"), "{err}");
}

#[test]
#[ignore = "timing"]
fn timing_sincos() {
    let n = 5_000_000;
    let t0 = std::time::Instant::now();
    let (mut acc, mut x) = (0.0, 0.1);
    for _ in 0..n {
        let (s, c) = sincos(x);
        acc += s + c;
        x += 1e-7;
    }
    eprintln!(
        "f64 sincos: {:.2} ns {acc}",
        t0.elapsed().as_secs_f64() / n as f64 * 1e9
    );
    fn lanes<T: Lane>(n: usize, label: &str) {
        struct Op<T>(usize, std::marker::PhantomData<T>);
        impl<T: Lane> pulp::WithSimd for Op<T> {
            type Output = f64;
            #[inline(always)]
            fn with_simd<S: pulp::Simd>(self, _: S) -> f64 {
                let (mut acc, mut x) = (T::splat(0.0), T::gather(|l| 0.1 * (l + 1) as f64));
                for _ in 0..self.0 {
                    let (s, c) = sincos(x);
                    acc = acc + s + c;
                    x = x + T::splat(1e-7);
                }
                acc.get(0)
            }
        }
        for dispatched in [true, false] {
            let t0 = std::time::Instant::now();
            let op = Op::<T>(n, std::marker::PhantomData);
            let a = if dispatched {
                pulp::Arch::new().dispatch(op)
            } else {
                pulp::WithSimd::with_simd(op, pulp::Scalar)
            };
            let ns = t0.elapsed().as_secs_f64() / (n * T::WIDTH) as f64 * 1e9;
            eprintln!("{label} sincos (dispatched: {dispatched}): {ns:.2} ns per lane {a}");
        }
    }
    lanes::<X4>(n, "X4");
    lanes::<X8>(n, "X8");
}

#[test]
#[ignore = "timing: cargo test --release --no-default-features lanes::tests::timing -- --ignored --nocapture"]
fn timing() {
    let arm = TwoLinkArm::new([1.3, 0.8], [0.6, 0.45], [0.3, 0.2], [0.04, 0.02], 9.81).unwrap();
    let traj = Trajectory::sinusoid(
        vec![0.2, -0.4],
        vec![0.5, 0.3],
        vec![2.0, 3.0],
        vec![0.0, 0.5],
    )
    .unwrap();
    let gains = Tracking::new(vec![0.9; 2], vec![20.0, 25.0]).unwrap();
    let c = Controller::Dob(
        DobTracking::new(vec![0.5, 0.1], vec![0.01, 0.02], gains, None, 1e-3).unwrap(),
    );
    let spec = RunSpec {
        t_final: 1.0,
        start: None,
        disturbance: Disturbance::default(),
        integrator: Integrator::RK4,
        torque_limit: None,
        record: [false, false, false, true, false],
        continuous: false,
    };
    let robot = Robot::TwoLink(arm);
    let p = plan(&robot, &c, &traj, &spec).unwrap();
    let (q0, qd0, _) = traj.eval(0.0);
    let steps = 1000;
    let mut bufs: Vec<Vec<MaybeUninit<f64>>> = (0..8)
        .map(|_| vec![MaybeUninit::new(0.0); 2 * steps])
        .collect();
    // (label, lanes, dispatched by pulp)
    for (label, width, dispatched) in [
        ("one run", 1, true),
        ("X8", 8, true),
        ("X8 baseline", 8, false),
    ] {
        let reps = 2000 / width;
        let t0 = std::time::Instant::now();
        for _ in 0..reps {
            let mut outs: Vec<Out<'_>> = bufs[..width]
                .iter_mut()
                .map(|b| {
                    [
                        &mut [][..],
                        &mut [][..],
                        &mut [][..],
                        &mut b[..],
                        &mut [][..],
                    ]
                })
                .collect();
            let plans: Vec<&Plan> = (0..width).map(|_| &p).collect();
            let starts: Vec<(&[f64], &[f64])> = (0..width).map(|_| (&q0[..], &qd0[..])).collect();
            let stop = Stop::default();
            let r = match (width, dispatched) {
                (1, _) => {
                    run_group_dispatched::<f64>(&plans, &starts, steps, 1e-3, &stop, &mut outs)
                }
                (_, true) => {
                    run_group_dispatched::<X8>(&plans, &starts, steps, 1e-3, &stop, &mut outs)
                }
                _ => two_link::run_group::<X8>(&plans, &starts, steps, 1e-3, &stop, &mut outs),
            };
            assert!(r.iter().all(|x| x.is_ok()));
        }
        let ns = t0.elapsed().as_secs_f64() / (reps * width * steps) as f64 * 1e9;
        eprintln!("{label}: {ns:.1} ns per run-step");
    }
}
