use super::*;
use crate::discrete::{c2d_tf, Method};
use crate::norm::peak_gain;
use crate::test_util::tf;

/// `1/(2 s^2)`: the mass of the paper's examples (`rho_p = 2`).
fn mass() -> TransferFunction {
    tf(&[1.0], &[0.0, 0.0, 2.0])
}

fn spec(n_i: usize, rejection: (f64, f64), roll_off: (f64, f64)) -> OptimalSpec {
    OptimalSpec {
        integrators: n_i,
        requirements: Requirements {
            rejection: vec![rejection],
            roll_off: vec![roll_off],
            ..Default::default()
        },
        ..Default::default()
    }
}

/// The binomial Q at 400 rad/s for the mass: the reference the bounds are taken from.
fn binomial_400(n_i: usize) -> QFilter {
    let spec = QSpec {
        cutoff: Some(400.0),
        integrators: n_i,
        ..Default::default()
    };
    design_q(&mass(), &spec).unwrap()
}

/// Bisection for a sign change of `h` on `[lo, hi]`.
fn bisect(h: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let hl = h(lo);
    assert!(hl * h(hi) < 0.0, "no sign change");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (h(mid) < 0.0) == (hl < 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The largest `|G(j w)|` over a dense log grid, evaluated from the coefficients directly.
fn dense_max(num: &[f64], den: &[f64], dt: Option<f64>, lo: f64, hi: f64) -> f64 {
    let ev = |c: &[f64], s: Complex64| {
        c.iter()
            .rev()
            .fold(Complex64::new(0.0, 0.0), |a, &k| a * s + k)
    };
    (0..40_001)
        .map(|k| {
            let w = lo * (hi / lo).powf(k as f64 / 40_000.0);
            let s = match dt {
                None => Complex64::new(0.0, w),
                Some(dt) => Complex64::from_polar(1.0, w * dt),
            };
            (ev(num, s) / ev(den, s)).norm()
        })
        .fold(0.0, f64::max)
}

#[test]
fn second_order_optimum_is_the_closed_form_corner() {
    // Q = 1/(b s^2 + a s + 1) (n_i = 1, rho_q = 2). The peaks depend on zeta = a / (2 sqrt b)
    // only and fall as zeta grows, so the optimum is the largest zeta the two bounds allow:
    // both active. |Q(j w1)| = c gives a^2 = (1/c^2 - (1 - b w1^2)^2) / w1^2; |1 - Q(j w0)| = r
    // then is one equation in b.
    let (w0, r, w1, c) = (1.0, 0.03, 100.0, 0.01);
    let (q, rep) = optimal_q(&mass(), &spec(1, (w0, r), (w1, c))).unwrap();
    let a2 = |b: f64| (1.0 / (c * c) - (1.0 - b * w1 * w1).powi(2)) / (w1 * w1);
    let h = |b: f64| {
        (b * b * w0.powi(4) + a2(b) * w0 * w0)
            - r * r * ((1.0 - b * w0 * w0).powi(2) + a2(b) * w0 * w0)
    };
    let b = bisect(h, 1.0 / (w1 * w1), (1.0 + 1.0 / c) / (w1 * w1));
    let a = a2(b).sqrt();
    let den = q.tf().den().coeffs();
    assert!(
        (den[1] - a).abs() < 1e-5 * a && (den[2] - b).abs() < 1e-5 * b,
        "{den:?} vs [1, {a}, {b}]"
    );
    // the objective in closed form: ||Q|| = 1/(2 zeta sqrt(1 - zeta^2)) and ||1 - Q||^2 =
    // 1 + max_x (2x - 1)/((1 - x)^2 + 4 zeta^2 x) (x = b w^2), maximised by golden section
    let zeta = a / (2.0 * b.sqrt());
    let q_peak = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
    let g = |x: f64| (2.0 * x - 1.0) / ((1.0 - x).powi(2) + 4.0 * zeta * zeta * x);
    let (mut lo, mut hi) = (0.5, 10.0);
    for _ in 0..200 {
        let (m1, m2) = (lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo));
        if g(m1) < g(m2) {
            lo = m1;
        } else {
            hi = m2;
        }
    }
    let om_peak = (1.0 + g(0.5 * (lo + hi))).sqrt();
    let want = q_peak.max(om_peak);
    assert!(
        (rep.objective - want).abs() < 2e-5 * want,
        "{} vs {want}",
        rep.objective
    );
    assert!(rep.certified && rep.converged);
    assert!(
        rep.checks.iter().all(|c| c.active && c.holds),
        "{:?}",
        rep.checks
    );
}

#[test]
fn results_keep_the_structure_and_the_certificate_is_exact() {
    let cont = mass();
    let zoh = c2d_tf(&mass(), 1e-3, Method::Zoh).unwrap();
    for (plant, n_i) in [(&cont, 2), (&cont, 3), (&zoh, 2)] {
        let (q, rep) = optimal_q(plant, &spec(n_i, (1.0, 0.03), (100.0, 0.01))).unwrap();
        assert!(rep.certified, "{rep:?}");
        // eq. (19): 1 - Q has exactly the factor v^n_i (s or delta) in its stored coefficients
        let om = q.one_minus().unwrap();
        assert!(om.num().coeffs()[..n_i].iter().all(|&c| c == 0.0));
        assert_eq!(q.integrators(), n_i);
        assert_eq!(q.order(), n_i + q.relative_degree() + q.n_u() - 1); // eq. (22)
                                                                        // the design block Q P_n^-1 is proper and stable
        let block = q.design_block().unwrap();
        assert!(block.is_proper() && block.is_stable().unwrap());
        // the exact peaks bound a dense evaluation from the z or s coefficients, and are
        // reached by it to the grid's resolution
        let qz = if q.dt().is_some() {
            q.tf().to_z().unwrap()
        } else {
            q.tf().clone()
        };
        let omz = if q.dt().is_some() {
            om.to_z().unwrap()
        } else {
            om.clone()
        };
        let hi = q.dt().map_or(1e4, |dt| std::f64::consts::PI / dt);
        let dq = dense_max(qz.num().coeffs(), qz.den().coeffs(), q.dt(), 1e-2, hi);
        let dom = dense_max(omz.num().coeffs(), omz.den().coeffs(), q.dt(), 1e-2, hi);
        assert!(dq <= rep.q_peak.gain * (1.0 + 1e-12) && dq > rep.q_peak.gain * (1.0 - 1e-6));
        assert!(
            dom <= rep.one_minus_peak.gain * (1.0 + 1e-12)
                && dom > rep.one_minus_peak.gain * (1.0 - 1e-6)
        );
        assert_eq!(rep.objective, rep.q_peak.gain.max(rep.one_minus_peak.gain));
    }
}

#[test]
fn optimum_is_not_beaten_by_the_best_prototype_or_nearby_designs() {
    // n_i = 3: an order-4 Q, with bounds 5 % looser than the binomial's at 400 rad/s (so that
    // prototypes are feasible). Every binomial and Butterworth Q meeting them, and every
    // feasible random perturbation of the optimum's denominator, has larger peaks.
    let b = binomial_400(3);
    let rej = 1.05 * b.one_minus().unwrap().frequency_response(&[40.0]).unwrap()[0].norm();
    let ro = 1.05 * b.tf().frequency_response(&[4000.0]).unwrap()[0].norm();
    let sp = spec(3, (40.0, rej), (4000.0, ro));
    let (q, rep) = optimal_q(&mass(), &sp).unwrap();
    let objective = |q: &QFilter| -> Option<f64> {
        let one = q.one_minus().ok()?;
        let r = one.frequency_response(&[40.0]).ok()?[0].norm();
        let roll = q.tf().frequency_response(&[4000.0]).ok()?[0].norm();
        (r <= rej && roll <= ro).then(|| {
            peak_gain(q.tf())
                .unwrap()
                .gain
                .max(peak_gain(&one).unwrap().gain)
        })
    };
    let mut proto_feasible = 0;
    let mut proto_best = f64::INFINITY;
    for k in 0..400 {
        let c = 40.0 * (100f64).powf(k as f64 / 399.0);
        for p in [Prototype::Binomial, Prototype::Butterworth] {
            let qp = design_q(&mass(), &prototype_spec(&sp, c, p)).unwrap();
            if let Some(v) = objective(&qp) {
                proto_best = proto_best.min(v);
                proto_feasible += 1;
            }
        }
    }
    assert!(proto_feasible > 0);
    assert!(
        rep.objective < proto_best,
        "{} vs prototypes {proto_best}",
        rep.objective
    );
    // perturbations: a deterministic pseudo-random sequence of relative steps of 1e-3
    let den = q.tf().den().coeffs().to_vec();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut feasible = 0;
    for _ in 0..300 {
        let f: Vec<f64> = den
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                if k == 0 {
                    1.0
                } else {
                    v * (1.0 + 1e-3 * rnd())
                }
            })
            .collect();
        let poles = Poly::new(f.clone()).unwrap().roots().unwrap();
        let Ok(qp) = q.with_denominator(Poly::new(f).unwrap(), poles) else {
            continue;
        };
        if let Some(v) = objective(&qp) {
            feasible += 1;
            assert!(v >= rep.objective * (1.0 - 1e-6), "{v} < {}", rep.objective);
        }
    }
    assert!(feasible > 30, "only {feasible} feasible perturbations");
}

#[test]
fn sampled_design_tends_to_the_continuous_one() {
    let sp = spec(2, (1.0, 0.03), (100.0, 0.01));
    let (_, cont) = optimal_q(&mass(), &sp).unwrap();
    for (dt, tol) in [(1e-3, 0.05), (1e-4, 0.005)] {
        let zoh = c2d_tf(&mass(), dt, Method::Zoh).unwrap();
        let (q, rep) = optimal_q(&zoh, &sp).unwrap();
        assert_eq!(q.dt(), Some(dt));
        assert!(rep.certified);
        let rel = (rep.objective - cont.objective).abs() / cont.objective;
        assert!(
            rel < tol,
            "dt = {dt}: {} vs {} ({rel:e})",
            rep.objective,
            cont.objective
        );
    }
}

#[test]
fn weight_noise_and_peak_bounds_hold_exactly() {
    // robust stability against |Delta| <= |W| with W = 2 s / (s + 60) (50 % above 60 rad/s
    // and more), noise |Q P_n^-1| <= 2e4 above 300 rad/s, and q_peak.
    let w = tf(&[0.0, 2.0], &[60.0, 1.0]);
    let sp = OptimalSpec {
        integrators: 2,
        objective: Objective::MaxRejection(vec![1.0]),
        requirements: Requirements {
            weight: Some(w.clone()),
            noise: vec![(300.0, 2e4)],
            q_peak: Some(1.4),
            ..Default::default()
        },
        ..Default::default()
    };
    let (q, rep) = optimal_q(&mass(), &sp).unwrap();
    assert!(rep.certified, "{rep:?}");
    let wq = w.try_mul(q.tf()).unwrap();
    let block = q.design_block().unwrap();
    let dense_w = dense_max(wq.num().coeffs(), wq.den().coeffs(), None, 1e-2, 1e6);
    let dense_n = dense_max(block.num().coeffs(), block.den().coeffs(), None, 300.0, 1e7);
    let dense_q = dense_max(
        q.tf().num().coeffs(),
        q.tf().den().coeffs(),
        None,
        1e-2,
        1e6,
    );
    for c in &rep.checks {
        let dense = match c.kind {
            Kind::Weight => dense_w,
            Kind::Noise => dense_n,
            Kind::QPeak => dense_q,
            other => panic!("{other:?}"),
        };
        assert!(
            c.holds && dense <= c.value * (1.0 + 1e-12) && dense > c.value * (1.0 - 1e-5),
            "{c:?} dense {dense}"
        );
    }
    // the objective is |1 - Q(j 1)|, evaluated directly
    let one = q.one_minus().unwrap().frequency_response(&[1.0]).unwrap()[0].norm();
    assert_eq!(rep.objective, one);
    assert!(rep.checks.iter().any(|c| c.active));
}

#[test]
fn infeasible_requirements_name_the_requirement_and_the_miss() {
    let err = |sp: OptimalSpec| match optimal_q(&mass(), &sp) {
        Err(e) => e,
        Ok((_, rep)) => panic!("expected an error, got {rep:?}"),
    };
    // closed forms: Q(0) = 1 and Q(j inf) = 0
    let mut sp = spec(2, (1.0, 0.03), (100.0, 0.01));
    sp.requirements.q_peak = Some(0.9);
    assert!(
        matches!(err(sp), Error::Infeasible(m) if m.contains("q_peak") && m.contains("Q(0) = 1"))
    );
    let mut sp = spec(2, (1.0, 0.03), (100.0, 0.01));
    sp.requirements.one_minus_peak = Some(0.99);
    assert!(matches!(err(sp), Error::Infeasible(m) if m.contains("one_minus_peak")));
    let mut sp = spec(2, (1.0, 0.03), (100.0, 0.01));
    sp.requirements.weight = Some(tf(&[1.5], &[1.0]));
    assert!(matches!(err(sp), Error::Infeasible(m) if m.contains("|W(0)| = 1.5")));
    // n_i = 1, rho_q = 2: |1 - Q(j)| >= b / |1 - b| with b = tau^2, so r = 0.01 needs
    // b <= 0.0099; |Q(j 100)| <= 1 / |1 - 1e4 b| needs b >= 0.0101. No such Q exists.
    match err(spec(1, (1.0, 0.01), (100.0, 0.01))) {
        Error::Infeasible(m) => assert!(m.contains("is not met") && m.contains("% over"), "{m}"),
        e => panic!("{e:?}"),
    }
    // no scale and no optimum; a run-away design
    let none = OptimalSpec {
        integrators: 2,
        ..Default::default()
    };
    assert!(matches!(err(none), Error::InvalidValue(m) if m.contains("no optimum")));
    let mut sp = spec(2, (1.0, 0.03), (100.0, 0.01));
    sp.requirements.roll_off.clear();
    assert!(matches!(err(sp), Error::InvalidValue(m) if m.contains("runs away")));
    // bad numbers name themselves
    let mut sp = spec(2, (1.0, 0.03), (100.0, 0.01));
    sp.requirements.rejection = vec![(f64::NAN, 0.1)];
    assert!(
        matches!(err(sp), Error::InvalidValue(m) if m.contains("rejection") && m.contains("NaN"))
    );
    let mut sp = spec(2, (1.0, 0.03), (100.0, 0.01));
    sp.requirements.roll_off = vec![(100.0, -1.0)];
    assert!(matches!(err(sp), Error::InvalidValue(m) if m.contains("-1")));
    let mut sp = spec(2, (1.0, 0.03), (100.0, 0.01));
    sp.order = Some(5);
    assert!(
        matches!(err(sp), Error::InvalidValue(m) if m.contains("order = 5") && m.contains("n_q = 3"))
    );
    let zoh = c2d_tf(&mass(), 1e-3, Method::Zoh).unwrap();
    let sp = spec(2, (1.0, 0.03), (4000.0, 0.01)); // above pi/dt
    assert!(matches!(optimal_q(&zoh, &sp), Err(Error::InvalidValue(m)) if m.contains("Nyquist")));
}

#[test]
fn peak_gain_from_is_the_supremum_of_the_band() {
    // |G| of 1/(s^2 + 0.2 s + 1) peaks at w ~ 1; above 2 rad/s it falls, so the band's
    // supremum is at its lower end, and |G(2j)| = 1/|1 - 4 + 0.4 j|.
    let g = tf(&[1.0], &[1.0, 0.2, 1.0]);
    let p = crate::norm::peak_gain_from(&g, 2.0).unwrap();
    let want = 1.0 / Complex64::new(-3.0, 0.4).norm();
    assert!((p.gain - want).abs() < 1e-15 && p.omega == 2.0);
    // below the resonance the band holds the full peak
    let full = peak_gain(&g).unwrap();
    assert_eq!(crate::norm::peak_gain_from(&g, 0.5).unwrap(), full);
    // discrete: the same, in theta
    let gz = c2d_tf(&g, 0.01, Method::Tustin { prewarp: None }).unwrap();
    let pz = crate::norm::peak_gain_from(&gz, 2.0).unwrap();
    let v = gz.frequency_response(&[2.0]).unwrap()[0].norm();
    assert!((pz.gain - v).abs() < 1e-14 && pz.omega == 2.0);
    assert!(crate::norm::peak_gain_from(&gz, 400.0).is_err());
}

#[test]
fn slowest_pole_bounds_every_pole() {
    // max_rejection at 40 rad/s under roll-off and peak bounds: the free optimum's slowest
    // pole is near 234 rad/s; slowest_pole = 300 must bind and hold
    let base = binomial_400(3);
    let ro = base.tf().frequency_response(&[4000.0]).unwrap()[0].norm();
    let mut sp = OptimalSpec {
        integrators: 3,
        objective: Objective::MaxRejection(vec![40.0]),
        requirements: Requirements {
            roll_off: vec![(4000.0, ro)],
            q_peak: Some(1.7),
            one_minus_peak: Some(1.5),
            ..Default::default()
        },
        ..Default::default()
    };
    let (_, free) = optimal_q(&mass(), &sp).unwrap();
    sp.requirements.slowest_pole = Some(300.0);
    let (q, rep) = optimal_q(&mass(), &sp).unwrap();
    assert!(rep.certified, "{rep:?}");
    assert!(
        rep.objective > free.objective,
        "a binding bound costs rejection"
    );
    // the poles by an independent root finder: eigenvalues of F's companion matrix
    let f = q.tf().den().coeffs();
    let n = f.len() - 1;
    let mut comp = nalgebra::DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        comp[(0, i)] = -f[n - 1 - i] / f[n];
        if i + 1 < n {
            comp[(i + 1, i)] = 1.0;
        }
    }
    let slowest = comp
        .complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(f64::INFINITY, f64::min);
    assert!(
        (300.0 * (1.0 - 1e-9)..300.0 * 1.01).contains(&slowest),
        "{slowest}"
    );
    let c = rep
        .checks
        .iter()
        .find(|c| c.kind == Kind::SlowestPole)
        .unwrap();
    assert!(
        c.holds && c.active && (c.value - slowest).abs() < 1e-8 * slowest,
        "{c:?}"
    );
}
