//! Tests of the DOB loop engine against closed forms, the exact stepper and the sampled
//! loop.

use super::loop_system::*;
use super::Grid;
use crate::def::Dob;
use crate::discrete::Method;
use crate::error::Error;
use crate::ode::Integrator;
use crate::qfilter::{design_q, Prototype, QSpec, UnstableZeros};
use crate::sim::signal::Friction;
use crate::test_util::tf;
use crate::tf::TransferFunction;

fn grid(t_end: f64, n: usize) -> Grid {
    Grid {
        t0: 0.0,
        h: t_end / n as f64,
        len: n + 1,
    }
}

/// The moving mass `1/(0.5 s^2)` with a PD controller and the binomial Q at 200 rad/s.
fn moving_mass() -> (TransferFunction, crate::qfilter::QFilter, TransferFunction) {
    let p = tf(&[1.0], &[0.0, 0.0, 0.5]);
    let q = q_for(&p, 200.0, 1);
    (p, q, tf(&[400.0, 40.0], &[1.0, 1e-3]))
}

fn q_for(p: &TransferFunction, w: f64, n_i: usize) -> crate::qfilter::QFilter {
    let spec = QSpec {
        cutoff: Some(w),
        integrators: n_i,
        relative_degree: None,
        prototype: Prototype::Binomial,
        unstable_zeros: UnstableZeros::Auto,
        delay: 0,
    };
    design_q(p, &spec).unwrap()
}

#[test]
fn exact_step_response_of_first_order_loop() {
    // P = 1/(s + a), C = k: y = k/(a + k) (1 - exp(-(a + k) t)) for a unit step r.
    let (a, k) = (2.0, 30.0);
    let sys = LoopSystem::new(&tf(&[1.0], &[a, 1.0]), Dob::None, Some(&tf(&[k], &[1.0]))).unwrap();
    let mut spec = SimSpec::new(grid(1.0, 1000));
    spec.r = vec![1.0; spec.grid.len];
    let out = sys.simulate(&spec).unwrap();
    for (t, y) in spec.grid.times().iter().zip(&out.signals[0]) {
        let want = k / (a + k) * (1.0 - (-(a + k) * t).exp());
        assert!((y - want).abs() < 1e-14, "t = {t}: {y} vs {want}");
    }
}

#[test]
fn a_set_stop_flag_ends_every_stepper() {
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let sys = LoopSystem::new(
        &tf(&[1.0], &[2.0, 1.0]),
        Dob::None,
        Some(&tf(&[30.0], &[1.0])),
    )
    .unwrap();
    let stop = crate::exec::Stop::new(Arc::new(AtomicBool::new(true)));
    let mut spec = SimSpec::new(grid(1.0, 10_000));
    spec.r = vec![1.0; spec.grid.len];
    for integrator in [None, Some(Integrator::Rk4 { substeps: 1 })] {
        spec.integrator = integrator;
        assert!(matches!(
            sys.simulate_until(&spec, &stop),
            Err(Error::Interrupted(_))
        ));
        // an unset flag changes nothing
        let free = crate::exec::Stop::new(Arc::new(AtomicBool::new(false)));
        assert_eq!(
            sys.simulate_until(&spec, &free).unwrap().signals,
            sys.simulate(&spec).unwrap().signals
        );
    }
    spec.integrator = None;
    spec.sampling = Some((1e-3, Method::Zoh));
    assert!(matches!(
        sys.simulate_until(&spec, &stop),
        Err(Error::Interrupted(_))
    ));
}

#[test]
fn separation_and_disturbance_step_closed_forms() {
    // P = P_n = 1/(m s), Q = 1/(tau s + 1), C = kp. r -> y is the loop without DOB:
    // 1 - exp(-a t), a = kp/m. A unit step d gives Y = tau/((tau s + 1)(m s + kp)):
    // y = (exp(-a t) - exp(-t/tau)) / (m (1/tau - a)).
    let (m, tau, kp) = (2.0, 1e-2, 30.0);
    let p = tf(&[1.0], &[0.0, m]);
    let q = q_for(&p, 1.0 / tau, 1);
    let c = tf(&[kp], &[1.0]);
    let sys = LoopSystem::new(&p, Dob::Def(&q), Some(&c)).unwrap();
    let a = kp / m;
    let mut spec = SimSpec::new(grid(0.5, 5000));
    spec.r = vec![1.0; spec.grid.len];
    let out = sys.simulate(&spec).unwrap();
    for (t, y) in spec.grid.times().iter().zip(&out.signals[0]) {
        assert!((y - (1.0 - (-a * t).exp())).abs() < 1e-13, "t = {t}: {y}");
    }
    let mut spec = SimSpec::new(grid(0.5, 5000));
    spec.d = vec![1.0; spec.grid.len];
    let out = sys.simulate(&spec).unwrap();
    for (t, y) in spec.grid.times().iter().zip(&out.signals[0]) {
        let want = ((-a * t).exp() - (-t / tau).exp()) / (m * (1.0 / tau - a));
        assert!((y - want).abs() < 1e-14, "t = {t}: {y} vs {want}");
    }
}

#[test]
fn internal_model_principle() {
    // Section 2.3: n_i integrators reject a polynomial disturbance of degree n_i - 1 exactly.
    let p = tf(&[1.0], &[0.0, 0.0, 0.5]);
    let c = tf(&[400.0, 40.0], &[1.0, 1e-3]);
    let mut spec = SimSpec::new(grid(4.0, 4000));
    spec.d = spec.grid.times(); // a unit ramp
    let end = |n_i| {
        let q = q_for(&p, 200.0, n_i);
        let sys = LoopSystem::new(&p, Dob::Def(&q), Some(&c)).unwrap();
        let y = *sys.simulate(&spec).unwrap().signals[0].last().unwrap();
        // final value of a unit ramp through H_dy = N / Delta with N(0) = 0: N'(0) / Delta(0)
        let l = crate::def::loop_tfs(&p, Dob::Def(&q), Some(&c)).unwrap();
        let (n, d) = (l.h_dy.num().coeffs(), l.h_dy.den().coeffs());
        assert_eq!(n[0], 0.0);
        (y, n.get(1).copied().unwrap_or(0.0) / d[0])
    };
    let ((one, want), (two, _)) = (end(1), end(2));
    assert!(
        want.abs() > 1e-6 && (one - want).abs() < 1e-9 * want.abs(),
        "{one} vs {want}"
    );
    assert!(two.abs() < 1e-12, "n_i = 2 rejects the ramp: {two}");
}

#[test]
fn rk4_and_sampled_converge_to_exact() {
    let (p, q, c) = moving_mass();
    let sys = LoopSystem::new(&p, Dob::Def(&q), Some(&c)).unwrap();
    let spec = |n| {
        let mut spec = SimSpec::new(grid(0.2, n));
        spec.r = spec.grid.times().iter().map(|t| (5.0 * t).sin()).collect();
        spec.d = vec![1.0; spec.grid.len];
        spec
    };
    let coarse = spec(1000);
    let exact = sys.simulate(&coarse).unwrap().signals[0].clone();
    let rk = |substeps| {
        let mut rk = coarse.clone();
        rk.integrator = Some(Integrator::Rk4 { substeps });
        max_diff(&sys.simulate(&rk).unwrap().signals[0], &exact)
    };
    // fourth order: halving the step divides the error by about 16
    let (r1, r2) = (rk(1), rk(2));
    assert!(r1 < 1e-7 && r2 < r1 / 12.0, "{r1} {r2}");
    let fine = spec(20000);
    let exact = sys.simulate(&fine).unwrap().signals[0].clone();
    let err = |ts: f64| {
        let mut s = fine.clone();
        s.sampling = Some((ts, Method::Zoh));
        max_diff(&sys.simulate(&s).unwrap().signals[0], &exact)
    };
    // sampling is first order in Ts
    let (e1, e2, e3) = (err(1e-3), err(1e-4), err(1e-5));
    let ymax = exact.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(
        e2 < e1 / 5.0 && e3 < e2 / 5.0 && e3 < 2e-3 * ymax,
        "{e1} {e2} {e3} {ymax}"
    );
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn generic_filter_equals_designed_q() {
    let (p, q, c) = moving_mass();
    let a = LoopSystem::new(&p, Dob::Def(&q), Some(&c)).unwrap();
    let filt = Dob::Filter {
        q: q.tf(),
        nominal: &p,
    };
    let b = LoopSystem::new(&p, filt, Some(&c)).unwrap();
    let mut spec = SimSpec::new(grid(1.0, 1000));
    spec.d = vec![1.0; spec.grid.len];
    let (ya, yb) = (a.simulate(&spec).unwrap(), b.simulate(&spec).unwrap());
    assert!(max_diff(&ya.signals[0], &yb.signals[0]) < 1e-12);
    assert!(max_diff(&ya.signals[4], &yb.signals[4]) < 1e-9);
}

#[test]
fn bad_input() {
    let p = tf(&[1.0], &[0.0, 0.0, 0.5]);
    let sys = LoopSystem::new(&p, Dob::None, Some(&tf(&[4.0, 4.0], &[1.0, 1e-2]))).unwrap();
    let run = |t: Vec<f64>| Grid::from_times(&t).and_then(|g| sys.simulate(&SimSpec::new(g)));
    assert!(
        matches!(run(vec![0.0, 1.0, 1.0]), Err(Error::InvalidValue(m)) if m.contains("strictly increasing"))
    );
    assert!(
        matches!(run(vec![0.0, 1.0, 3.0]), Err(Error::InvalidValue(m)) if m.contains("uniformly"))
    );
    assert!(matches!(run(vec![0.0]), Err(Error::InvalidValue(_))));
    let mut s = SimSpec::new(grid(1.0, 100));
    s.d = vec![0.0; 100];
    assert!(matches!(sys.simulate(&s), Err(Error::Dimension(_))));
    let mut s = SimSpec::new(grid(1.0, 100));
    s.r = vec![0.0; 101];
    s.r[3] = f64::NAN;
    assert!(matches!(sys.simulate(&s), Err(Error::InvalidValue(m)) if m.contains("index 3")));
    let mut s = SimSpec::new(grid(1.0, 100));
    s.sampling = Some((0.015, Method::Zoh));
    assert!(matches!(sys.simulate(&s), Err(Error::InvalidValue(m)) if m.contains("multiple")));
    // a fast mode for RK4: derivative filter at 1e-2 s with h = 0.1 s
    let mut s = SimSpec::new(grid(1.0, 10));
    s.integrator = Some(Integrator::Rk4 { substeps: 1 });
    let err = sys.simulate(&s).unwrap_err();
    assert!(
        matches!(&err, Error::Numerical(m) if m.contains("2.5") && m.contains("substeps")),
        "{err}"
    );
    s.integrator = Some(Integrator::Rk4 { substeps: 100 });
    assert!(sys.simulate(&s).is_ok());
    // friction needs the velocity: a relative-degree-1 plant has it only through the input
    let p1 = tf(&[1.0], &[1.0, 1.0]);
    let sys1 = LoopSystem::new(&p1, Dob::None, None).unwrap();
    let mut s = SimSpec::new(grid(1.0, 10));
    s.nonlinear.friction = Some(Friction {
        coulomb: 1.0,
        viscous: 0.0,
        smoothing: None,
    });
    assert!(
        matches!(sys1.simulate(&s), Err(Error::InvalidValue(m)) if m.contains("relative degree"))
    );
    // an algebraic loop: P = 1, C = -1
    let e = LoopSystem::new(&tf(&[1.0], &[1.0]), Dob::None, Some(&tf(&[-1.0], &[1.0])));
    assert!(matches!(e, Err(Error::Improper(m)) if m.contains("algebraic loop")));
    // an improper controller
    let e = LoopSystem::new(&p, Dob::None, Some(&tf(&[1.0, 1.0], &[1.0])));
    assert!(matches!(e, Err(Error::Improper(_))));
}

#[test]
fn initial_position_with_a_dob_at_the_setpoint_stays_put() {
    let (p, q, c) = moving_mass();
    let sys = LoopSystem::new(&p, Dob::Def(&q), Some(&c)).unwrap();
    for sampling in [None, Some((1e-3, Method::Zoh))] {
        let mut spec = SimSpec::new(grid(0.5, 500));
        spec.r = vec![0.3; 501];
        spec.y0 = vec![0.3];
        spec.sampling = sampling;
        let out = sys.simulate(&spec).unwrap();
        let dev = out.signals[0]
            .iter()
            .fold(0.0f64, |a, y| a.max((y - 0.3).abs()));
        let dhat = out.signals[4].iter().fold(0.0f64, |a, d| a.max(d.abs()));
        assert!(dev < 1e-12 && dhat < 1e-9, "{sampling:?}: {dev} {dhat}");
    }
}

#[test]
fn divergence_names_the_step() {
    // P = 1/(s - 1) open loop with u_a = r = 0 and y(0) = 1 grows like e^t: overflow.
    let sys = LoopSystem::new(&tf(&[1.0], &[-50.0, 1.0]), Dob::None, None).unwrap();
    let mut s = SimSpec::new(grid(100.0, 1000));
    s.y0 = vec![1.0];
    let err = sys.simulate(&s).unwrap_err();
    assert!(
        matches!(&err, Error::Numerical(m) if m.contains("diverged at step")),
        "{err}"
    );
}
