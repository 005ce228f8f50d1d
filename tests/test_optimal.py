"""optimal_q (section 2.4, step 5) against mpmath optima, sympy, scipy and python-control."""

from __future__ import annotations

import pickle

import control as ct
import mpmath as mp
import numpy as np
import pytest
import scipy.optimize as so
import sympy as sp
from mp_reference import coefficients, mp_peak, mp_sup

import dobkit

from helpers import s_sym, to_sympy

s = dobkit.tf("s")
MASS = 1 / (2 * s**2)
REQ = {"rejection": (1.0, 0.03), "roll_off": (100.0, 0.01)}


def _structure_holds(q: dobkit.QFilter, n_i: int) -> None:
    """Eq. (19) and requirement 1 of section 2.1, in exact rationals: ``s^n_i`` divides the
    numerator of ``1 - Q``, ``Q(0) = 1``, and ``Q P_n^-1`` is proper with Hurwitz denominator.
    """
    om = sp.together(to_sympy(q.one_minus_q()))
    num, _ = sp.fraction(om)
    assert sp.rem(sp.Poly(num, s_sym), sp.Poly(s_sym**n_i, s_sym)).is_zero
    assert sp.simplify(to_sympy(q).subs(s_sym, 0) - 1) == 0
    block = to_sympy(q) / to_sympy(q.nominal)
    bn, bd = sp.fraction(sp.cancel(sp.together(block)))
    assert sp.degree(bn, s_sym) <= sp.degree(bd, s_sym)
    roots = sp.Poly(bd, s_sym).nroots(n=30)
    assert all(sp.re(r) < 0 for r in roots)


def _mp_second_order_optimum(w0, r, w1, c):
    """The optimum over Q = 1/(tau^2 s^2 + 2 zeta tau s + 1) (n_i = 1) of max(||Q||, ||1 - Q||)
    subject to |1 - Q(j w0)| <= r and |Q(j w1)| <= c, in mpmath.

    The peaks depend on zeta only (tau scales frequency). For each zeta, |1 - Q(j w0)| grows
    with tau and |Q(j w1)| falls, so the feasible taus are [tau_c(zeta), tau_r(zeta)], each the
    root of an equality; the feasible zetas are where tau_c <= tau_r. The objective is
    minimised over them by golden-section search.
    """
    mp.mp.dps = 30

    def q_of(tau, zeta, w):
        sj = mp.mpc(0, w)
        return 1 / (tau**2 * sj**2 + 2 * zeta * tau * sj + 1)

    def tau_r(zeta):  # |1 - Q(j w0)| = r, on the rising side
        return mp.findroot(
            lambda t: abs(1 - q_of(t, zeta, w0)) - r, (mp.mpf("1e-6"), 10 / w0), solver="bisect"
        )

    def tau_c(zeta):  # |Q(j w1)| = c, on the falling side (above the resonance)
        return mp.findroot(lambda t: abs(q_of(t, zeta, w1)) - c, (2 / w1, 10 / w0), solver="bisect")

    def peaks(zeta):
        def logmag(f):
            return lambda lw: abs(f(mp.e**lw))

        qa = logmag(lambda w: q_of(1, zeta, w))
        oa = logmag(lambda w: 1 - q_of(1, zeta, w))
        best = mp.mpf(1)
        for g in (qa, oa):
            xs = [mp.mpf(-3) + 6 * mp.mpf(k) / 200 for k in range(201)]
            k = max(range(201), key=lambda i: g(xs[i]))
            a, b = xs[max(k - 1, 0)], xs[min(k + 1, 200)]
            phi = (mp.sqrt(5) - 1) / 2
            for _ in range(70):
                c1, c2 = b - phi * (b - a), a + phi * (b - a)
                a, b = (a, c2) if g(c1) >= g(c2) else (c1, b)
            best = max(best, g((a + b) / 2))
        return best

    # the largest feasible zeta: tau_c(zeta) = tau_r(zeta)
    z_max = mp.findroot(
        lambda z: tau_r(z) - tau_c(z), (mp.mpf("0.02"), mp.mpf("0.9")), solver="bisect"
    )
    # scalar search over the feasible zetas for the smallest objective
    a, b = mp.mpf("0.02"), z_max
    phi = (mp.sqrt(5) - 1) / 2
    for _ in range(50):
        c1, c2 = b - phi * (b - a), a + phi * (b - a)
        a, b = (a, c2) if peaks(c1) <= peaks(c2) else (c1, b)
    zeta = (a + b) / 2
    tau = tau_c(zeta)
    return float(peaks(zeta)), float(zeta), float(tau)


def test_second_order_optimum_matches_the_mpmath_scalar_search():
    want, zeta, tau = _mp_second_order_optimum(1.0, 0.03, 100.0, 0.01)
    q, report = dobkit.optimal_q(MASS, integrators=1, **REQ)
    den = np.asarray(q.den)  # tau^2 s^2 + 2 zeta tau s + 1
    assert den[-1] == 1.0
    assert den[0] == pytest.approx(tau**2, rel=1e-5)
    assert den[1] == pytest.approx(2 * zeta * tau, rel=1e-5)
    # the design keeps each bound with a 1e-6 relative margin (so that it holds exactly, not
    # to the solver's tolerance), which moves this corner optimum by O(1e-6): never below it
    assert want <= report.objective <= want * (1 + 1e-5)
    assert report.certified and report.converged
    assert {c.kind for c in report.active} == {"rejection", "roll_off"}
    _structure_holds(q, 1)


@pytest.mark.parametrize("n_i", [2, 3])
def test_exact_peaks_and_structure_of_every_result(n_i):
    q, report = dobkit.optimal_q(MASS, integrators=n_i, **REQ)
    assert q.order == n_i + 1 and q.integrators == n_i and q.prototype == "optimal"
    _structure_holds(q, n_i)
    # the report's peaks are the mpmath suprema of the exact coefficients
    for g, (gain, _) in ((q, report.q_peak), (q.one_minus_q(), report.one_minus_peak)):
        ref, _ = mp_sup(*coefficients(g)[:2], points=400)
        assert gain == pytest.approx(ref, rel=1e-9)
    assert report.objective == max(report.q_peak[0], report.one_minus_peak[0])
    for c in report.checks:
        f = q.one_minus_q() if c.kind == "rejection" else q
        assert c.value == pytest.approx(
            abs(ct.tf(list(f.num), list(f.den))(1j * c.omega)), rel=1e-12
        )
        assert c.holds and c.value <= c.bound


def _scipy_best(n_i: int, starts: int = 8) -> float:
    """What a user would write: Nelder-Mead over the log pole parameters of an order-(n_i + 1)
    Q of the eq. (18) structure, a dense-grid peak objective and a penalty for the bounds;
    the best of several starts, judged by dobkit's exact peaks.
    """
    w = np.logspace(-2, 4, 3000)
    n_q = n_i + 1

    def qfilter(p):
        den = np.concatenate([[1.0], np.exp(p)])  # ascending f_0..f_nq, positive
        num = den[:n_i]
        return num, den

    def obj(p):
        num, den = qfilter(p)
        jw = 1j * w
        qv = np.polyval(num[::-1], jw) / np.polyval(den[::-1], jw)
        if np.any(np.real(np.roots(den[::-1])) >= 0):
            return 1e6
        rej = abs(1 - np.polyval(num[::-1], 1j) / np.polyval(den[::-1], 1j))
        roll = abs(np.polyval(num[::-1], 100j) / np.polyval(den[::-1], 100j))
        pen = 1e3 * (max(0, rej / 0.03 - 1) + max(0, roll / 0.01 - 1))
        return max(abs(qv).max(), abs(1 - qv).max()) + pen

    best = np.inf
    rng = np.random.default_rng(1)
    for _ in range(starts):
        tau = 10 ** rng.uniform(-1.5, -0.5)
        p0 = np.log([float(sp.binomial(n_q, j)) * tau**j for j in range(1, n_q + 1)])
        res = so.minimize(
            obj, p0, method="Nelder-Mead", options={"maxiter": 4000, "xatol": 1e-10, "fatol": 1e-12}
        )
        num, den = qfilter(res.x)
        q = dobkit.tf(num[::-1], den[::-1])
        rej = abs((1 - q)(1j))
        roll = abs(q(100j))
        if rej <= 0.03 and roll <= 0.01:
            best = min(best, max(dobkit.peak_gain(q)[0], dobkit.peak_gain(1 - q)[0]))
    return best


@pytest.mark.parametrize("n_i", [2, 3])
def test_no_worse_than_scipy_over_the_poles(n_i):
    _, report = dobkit.optimal_q(MASS, integrators=n_i, **REQ)
    best = _scipy_best(n_i)
    assert np.isfinite(best), "scipy found no feasible Q: nothing was compared"
    assert report.objective <= best * (1 + 1e-6)


def test_sampled_design_in_delta_keeps_the_structure():
    dt = 1e-3
    zoh = dobkit.c2d(MASS, dt, "zoh")
    q, report = dobkit.optimal_q(zoh, integrators=2, **REQ)
    assert q.dt == dt and report.certified
    assert q.var == "delta"
    # (z - 1)^n_i: the delta numerator of 1 - Q has n_i exact zero low coefficients
    om = q.one_minus_q()
    assert list(om.delta_num[-2:]) == [0.0, 0.0]
    for g, (gain, _) in ((q, report.q_peak), (om, report.one_minus_peak)):
        ref, _ = mp_sup(*coefficients(g)[:2], dt=dt, points=400, delta=True)
        assert gain == pytest.approx(ref, rel=1e-9)
    # and it tends to the continuous optimum
    _, cont = dobkit.optimal_q(MASS, integrators=2, **REQ)
    assert report.objective == pytest.approx(cont.objective, rel=0.05)


def _ct(g):
    return ct.tf(list(g.num), list(g.den))


def test_robust_weight_constrained_design_on_python_control():
    # measured: the mass with an unmodelled compliant mode at 150 rad/s (zeta = 0.05)
    w = np.logspace(-1, 3, 300)
    wr, zr = 150.0, 0.05
    P = 1 / (2 * (1j * w) ** 2) * wr**2 / ((1j * w) ** 2 + 2 * zr * wr * 1j * w + wr**2)
    W = dobkit.fit_weight((w, P), MASS, order=2)
    q, report = dobkit.optimal_q(MASS, integrators=2, rejection=(1.0, 0.03), weight=W)
    assert report.certified
    byk = {c.kind: c for c in report.checks}
    assert byk["weight"].active and byk["weight"].value < 1
    wd = np.logspace(-2, 5, 20000)
    wq = np.abs((_ct(W) * _ct(q))(1j * wd))
    assert wq.max() < 1.0 and wq.max() == pytest.approx(byk["weight"].value, rel=1e-5)
    # the true plant's inner DOB loop is stable (small gain, section 2.4): the roots of its
    # characteristic polynomial by numpy, without the mass's two poles at s = 0 (exact zero
    # coefficients: no controller moves them here)
    p_true = MASS * wr**2 / (s**2 + 2 * zr * wr * s + wr**2)
    char = np.asarray(dobkit.dob_loop(p_true, q, None, nominal=MASS)["char_poly"])
    assert list(char[-2:]) == [0.0, 0.0]
    assert np.all(np.roots(char[:-2]).real < 0)


def test_noise_bound_holds_on_python_control():
    q, report = dobkit.optimal_q(
        MASS, integrators=2, objective="max_rejection", at=1.0, noise=(300.0, 2e4), q_peak=1.5
    )
    assert report.certified
    block = _ct(q) / _ct(MASS)
    wn = np.logspace(np.log10(300.0), 6, 5000)
    dense = np.abs(block(1j * wn)).max()
    byk = {c.kind: c for c in report.checks}
    assert dense <= 2e4 and dense == pytest.approx(byk["noise"].value, rel=1e-6)
    assert byk["q_peak"].value <= 1.5
    assert report.objective == pytest.approx(abs((1 - q)(1j)), rel=1e-13)


def test_result_is_a_qfilter_everywhere():
    q, _ = dobkit.optimal_q(MASS, integrators=2, **REQ)
    q2 = pickle.loads(pickle.dumps(q))
    assert list(q2.num) == list(q.num) and list(q2.den) == list(q.den)
    loop = dobkit.dob_loop(MASS, q, dobkit.pid(kp=40.0, kd=12.0, tau_f=1e-3))
    assert np.all(np.roots(loop["char_poly"]).real < 0)
    qd = dobkit.c2d(q, 1e-3, "zoh")
    assert qd.integrators == 2


def test_infeasible_and_bad_requirements_are_typed():
    with pytest.raises(dobkit.InfeasibleError, match=r"q_peak.*Q\(0\) = 1"):
        dobkit.optimal_q(MASS, integrators=2, q_peak=0.9, **REQ)
    # n_i = 1: |1 - Q(j)| >= tau^2 / |1 - tau^2| needs tau^2 <= 0.0099 for 0.01, while
    # |Q(100 j)| <= 0.01 needs tau^2 >= 0.0101: no such Q exists
    with pytest.raises(dobkit.InfeasibleError, match=r"is not met.*% over"):
        dobkit.optimal_q(MASS, integrators=1, rejection=(1.0, 0.01), roll_off=(100.0, 0.01))
    with pytest.raises(dobkit.InvalidValueError, match="no optimum"):
        dobkit.optimal_q(MASS, integrators=2)
    with pytest.raises(dobkit.InvalidValueError, match="runs away"):
        dobkit.optimal_q(MASS, integrators=2, rejection=(1.0, 0.03))
    with pytest.raises(dobkit.InvalidValueError, match=r"rejection.*NaN"):
        dobkit.optimal_q(MASS, integrators=2, rejection=(float("nan"), 0.1), roll_off=(100.0, 0.01))
    with pytest.raises(dobkit.InvalidValueError, match="objective"):
        dobkit.optimal_q(MASS, integrators=2, objective="fastest", **REQ)
    with pytest.raises(dobkit.InvalidValueError, match="order = 7"):
        dobkit.optimal_q(MASS, integrators=2, order=7, **REQ)
    with pytest.raises(TypeError, match="rejection"):
        dobkit.optimal_q(MASS, integrators=2, rejection="fast", roll_off=(100.0, 0.01))
    with pytest.raises(dobkit.TimebaseError):
        dobkit.optimal_q(MASS, integrators=2, weight=dobkit.c2d(s / (s + 50), 1e-3), **REQ)


def test_bounds_the_steps_leave_out_still_hold():
    # the steps include only rows near their bound: a step must not break the others
    q, report = dobkit.optimal_q(
        MASS, integrators=2, objective="max_rejection", at=1.0, noise=(100.0, 2e3), q_peak=1.5
    )
    assert report.certified and report.q_peak[0] <= 1.5
    ref, _ = mp_sup(*coefficients(q)[:2], points=400)
    assert ref <= 1.5


def test_a_bound_at_its_structural_limit_is_met():
    # q_peak = 1 is Q(0) = 1 with no amplification anywhere (a Butterworth-like Q meets it)
    qb = dobkit.design_q(MASS, cutoff=7.0, integrators=1, prototype="butterworth")
    assert dobkit.peak_gain(qb)[0] == 1.0
    q, report = dobkit.optimal_q(
        MASS, integrators=1, q_peak=1.0, rejection=(1.0, 0.3), roll_off=(100.0, 0.01)
    )
    assert report.certified
    ref, _ = mp_sup(*coefficients(q)[:2], points=400)
    assert ref <= 1.0 + 1e-15


def test_sampled_design_with_delay_does_not_run_away():
    # every stable pole of a discrete Q has |delta| < 2/dt: nothing can run fast
    zoh = dobkit.c2d(MASS, 1e-4, "zoh")
    q, report = dobkit.optimal_q(
        zoh, integrators=2, delay=1, rejection=(1.0, 0.03), noise=(50.0, 5e3)
    )
    assert report.certified and q.delay == 1


def test_budget_and_ill_posed_objectives_are_not_called_infeasible():
    with pytest.raises(dobkit.InvalidValueError, match="max_iter must be >= 1"):
        dobkit.optimal_q(MASS, integrators=2, max_iter=0, **REQ)
    with pytest.warns(RuntimeWarning, match="before converging"):
        _, report = dobkit.optimal_q(MASS, integrators=2, max_iter=2, **REQ)
    # cut off by max_iter: every requirement may hold, but it is not certified
    assert not report.certified and not report.converged
    # max_rejection with nothing bounding |Q| everywhere: a resonance lowers |1 - Q| for free
    with pytest.raises(dobkit.InvalidValueError, match="no optimum"):
        dobkit.optimal_q(MASS, integrators=2, objective="max_rejection", at=1.0)
    # both bounds at 10 rad/s are feasible (this hand-built Q meets them) but leave the
    # high frequencies free: a run-away, not an infeasibility
    qh = dobkit.design_q(MASS, integrators=2, prototype=dobkit.tf([1], [1e-4, 0.1, 1, 1]))
    assert abs(qh(10j)) <= 0.9 and abs((1 - qh)(10j)) <= 0.9
    with pytest.raises(dobkit.InvalidValueError, match="runs away"):
        dobkit.optimal_q(MASS, integrators=2, rejection=(10.0, 0.9), roll_off=(10.0, 0.9))
    # a 1-D array is one (omega, bound) pair
    _, r2 = dobkit.optimal_q(
        MASS, integrators=2, rejection=np.array([1.0, 0.03]), roll_off=np.array([100.0, 0.01])
    )
    assert r2.certified


def test_phase_one_does_not_hide_resonances_between_grid_points():
    # a second review's case: phase I used to park lightly damped poles between grid points
    # and then call a feasible q_peak infeasible
    zoh = dobkit.c2d(1 / (s * (s + 1)), 1e-3, "zoh")
    kw = {"integrators": 2, "delay": 2, "rejection": (1.0, 0.02), "noise": (100.0, 2e4)}
    for extra in ({"q_peak": 1.7}, {"one_minus_peak": 2.0}):
        q, report = dobkit.optimal_q(zoh, **kw, **extra)
        assert report.certified
        ((name, bound),) = extra.items()
        g = q if name == "q_peak" else q.one_minus_q()
        ref, _ = mp_sup(*coefficients(g)[:2], dt=1e-3, points=400, delta=True)
        assert ref <= bound
    # ||1 - Q|| >= 1 for a strictly proper discrete Q too (Jensen): refused up front
    with pytest.raises(dobkit.InfeasibleError, match="Jensen"):
        dobkit.optimal_q(
            zoh, integrators=1, one_minus_peak=0.99, rejection=(1.0, 0.5), roll_off=(100.0, 0.5)
        )


def test_an_infimum_no_q_attains_is_refused():
    """Trust round 3: ``n_i = 2`` on ``1/s`` with a rejection bound and a weight. The iteration
    let a slow pole-zero pair run towards 0 and called its max_iter result (peak 1.00212)
    "certified", while ``prototype=[-0.0034, -150]`` meets both bounds with a peak of
    1.0000225 (mpmath below): the infimum 1 is not attained. Refused, naming the fix.
    """
    s = dobkit.tf("s")
    W = 0.3 * (s / 50 + 1) / (s / 3000 + 1)
    with pytest.raises(dobkit.InvalidValueError, match=r"runs away.*slowest_pole="):
        dobkit.optimal_q(1 / s, integrators=2, rejection=(1.0, 0.01), weight=W)
    beat = dobkit.design_q(1 / s, integrators=2, prototype=[-0.0034, -150.0])
    peak, _ = mp_peak(beat.num, beat.den)
    assert 1 < float(peak) < 1.00003
    assert abs(complex((1 - beat)(1j))) <= 0.01
    weighted = W * beat
    assert float(mp_peak(weighted.num, weighted.den)[0]) < 1
    # bounded settling: a well-posed problem, which converges
    _, report = dobkit.optimal_q(
        1 / s, integrators=2, rejection=(1.0, 0.01), weight=W, slowest_pole=0.5
    )
    assert report.converged and report.certified


def test_a_run_cut_off_by_max_iter_is_not_certified():
    """Every requirement holds exactly after 3 steps, but a stationary point was not
    reached: a warning, and ``certified`` False.
    """
    s = dobkit.tf("s")
    with pytest.warns(RuntimeWarning, match="not certified as an optimum"):
        _, report = dobkit.optimal_q(
            1 / (2 * s**2),
            integrators=2,
            rejection=(1.0, 0.03),
            roll_off=(100.0, 0.01),
            max_iter=3,
        )
    assert not report.converged and not report.certified
    assert all(c.holds for c in report.checks)
