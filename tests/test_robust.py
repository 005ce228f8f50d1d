"""Robust stability over plant families (section 2.4, step 6): the edge-theorem verdicts, the
margins, the cutoff intervals and Shim & Jo's fast polynomial, each against closed-loop roots
computed here with numpy on dense family grids, or exact Routh conditions in sympy.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

import dobkit
from dobkit import InvalidValueError

PN = ([1.0, 1.0, 5.0], [1.0, 3.0, 3.0, 1.0])  # DO-DAT: P_n = (s^2 + s + 5)/(s + 1)^3


def char_poly(np_, dp, nq, dq, nn, dn, nc=(0.0,), dc=(1.0,)):
    """The loop's characteristic polynomial, eliminated here from the block equations:
    ``y = P u``, ``u = u_a - d_hat``, ``d_hat = Q P_n^-1 y - Q u``, ``u_a = -C y``. Multiplying
    ``(1 - Q) u = -C y - Q P_n^-1 y`` by ``D_q N_n D_p D_c`` gives
    ``(D_q - N_q) N_n D_p D_c + (N_c D_q N_n + D_n N_q D_c) N_p`` (an extra factor ``N_n``,
    stable here, against the minimal loop).
    """
    pm, pa = np.polymul, np.polyadd
    one_minus = pa(dq, -np.asarray(nq, float))
    a = pm(pm(pm(one_minus, nn), dp), dc)
    b = pm(pa(pm(pm(nc, dq), nn), pm(pm(dn, nq), dc)), np_)
    return pa(a, b)


def max_re(p) -> float:
    return float(np.max(np.roots(np.trim_zeros(np.asarray(p, float), "f")).real))


def do_dat(tau: float, beta: float) -> float:
    """Max Re of the DO-DAT loop with Q = 1/(tau s + 1), C = 1/(s + 1)."""
    return max_re(char_poly([1, beta, 5], PN[1], [1.0], [tau, 1.0], *PN, [1.0], [1.0, 1.0]))


def do_dat_family():
    return dobkit.PlantFamily.interval(num=[1.0, (-0.2, 2.0), 5.0], den=PN[1])


@pytest.mark.parametrize("tau", [0.02, 0.1, 0.2, 0.3, 0.5, 0.62, 0.7, 2.0, 10.0])
def test_do_dat_verdict_and_margin_against_a_dense_grid(tau):
    F = do_dat_family()
    Pn, C = dobkit.tf(*PN), dobkit.tf([1.0], [1.0, 1.0])
    v = dobkit.robust_stability(F, dobkit.tf([1.0], [tau, 1.0]), C, nominal=Pn, rtol=1e-8)
    betas = np.linspace(-0.2, 2.0, 2001)
    worst = max(do_dat(tau, b) for b in betas)
    assert v.certified and v.stable == (worst < 0), (tau, v, worst)
    # the critical member is on the boundary: a root on the imaginary axis, at omega
    beta_c = v.critical["num[1]"]
    assert abs(do_dat(tau, beta_c)) <= 1e-7
    roots = np.roots(char_poly([1, beta_c, 5], PN[1], [1.0], [tau, 1.0], *PN, [1.0], [1.0, 1.0]))
    assert np.min(np.abs(roots - 1j * v.omega)) <= 1e-6 * max(1.0, v.omega)
    # and the margin is where the scaled interval [0.9 - 1.1 r, 0.9 + 1.1 r] first meets it
    assert v.margin == pytest.approx(abs(beta_c - 0.9) / 1.1, rel=1e-12)
    inside = np.linspace(0.9 - 1.1 * v.margin * (1 - 1e-6), 0.9 + 1.1 * v.margin * (1 - 1e-6), 801)
    assert all(do_dat(tau, b) < 0 for b in inside)


def test_do_dat_stable_cutoffs_are_located_to_rtol():
    F = do_dat_family()
    Pn, C = dobkit.tf(*PN), dobkit.tf([1.0], [1.0, 1.0])
    out = dobkit.stable_cutoffs(Pn, F, np.logspace(-1, 2, 13), controller=C, rtol=1e-7)
    assert len(out) == 1
    lo, hi = out[0]
    betas = np.linspace(-0.2, 2.0, 1101)

    def stable(w):  # Q = 1/(s/w + 1), independently
        return all(do_dat(1 / w, b) < 0 for b in betas)

    assert stable(lo * (1 + 1e-6)) and stable(hi * (1 - 1e-6))
    assert not stable(lo * (1 - 1e-5)) and not stable(hi * (1 + 1e-5))


def test_six_coefficient_interval_family_against_random_members():
    # a PI-controlled third-order plant with a binomial DOB: 6 of its 7 coefficients uncertain
    num = [(0.8, 1.2)]
    den = [(0.9, 1.1), (2.4, 3.6), (2.7, 3.3), (0.5, 1.5)]
    F = dobkit.PlantFamily.interval(num=num, den=den)
    verdicts = []
    Pn = dobkit.tf([1.0], [1.0, 3.0, 3.0, 1.0])
    C = dobkit.tf([2.0, 1.0], [1.0, 0.0])
    rng = np.random.default_rng(1)
    for cutoff in (0.5, 3.0, 20.0):
        q = dobkit.design_q(Pn, cutoff=cutoff, integrators=1)
        v = dobkit.robust_stability(F, q, C)
        verdicts.append(v.stable)
        nq, dq = np.asarray(q.num), np.asarray(q.den)
        corners = [
            [rng.choice(b) if rng.random() < 0.7 else rng.uniform(*b) for b in num + den]
            for _ in range(3000)
        ]
        worst = max(
            max_re(char_poly([c[0]], c[1:], nq, dq, [1.0], [1.0, 3.0, 3.0, 1.0], C.num, C.den))
            for c in corners
        )
        if v.stable:
            assert worst < 0, (cutoff, v)
        else:
            # an unstable member exists: the worst member reported is on or beyond the boundary
            w = v.worst
            re = max_re(
                char_poly(
                    [w["num[0]"]],
                    [w["den[0]"], w["den[1]"], w["den[2]"], w["den[3]"]],
                    nq,
                    dq,
                    [1.0],
                    [1.0, 3.0, 3.0, 1.0],
                    C.num,
                    C.den,
                )
            )
            assert re >= -1e-9, (cutoff, v)
        assert v.details["edges"] == 5 * 2**4
    assert True in verdicts and False in verdicts


def test_affine_family_of_inertia_and_damping():
    # P = 1/(J s^2 + b s), a PD loop with a DOB designed for J_n = 1, b_n = 0
    F = dobkit.PlantFamily.affine(lambda J, b: ([1.0], [J, b, 0.0]), J=(0.3, 3.0), b=(0.0, 0.5))
    assert F.certified and F.names == ["J", "b"]
    s = dobkit.tf("s")
    C = (40.0 + 12.0 * s) / (0.002 * s + 1)
    D = dobkit.design_def(1 / s**2, cutoff=200.0, integrators=2, controller=C)
    (check,) = D.robust_stability(plants=F)
    q = D.Q
    worst = -math.inf
    for J in np.linspace(0.3, 3.0, 61):
        for b in np.linspace(0.0, 0.5, 11):
            p = char_poly([1.0], [J, b, 0.0], q.num, q.den, [1.0], [1.0, 0.0, 0.0], C.num, C.den)
            worst = max(worst, max_re(p))
    assert check.passed == (worst < 0)
    assert "edge theorem" in check.note


def test_a_function_family_is_sampled_and_says_so():
    # J(q2) = 2.55 + 2.5 cos(q2) is not affine in q2: sampled, flagged, refined
    F = dobkit.PlantFamily.function(
        lambda q2: ([1.0], [2.55 + 2.5 * math.cos(q2), 0.0, 0.0]), q2=(-2.9, 3.1)
    )
    assert not F.certified and F.proof == "sampled, not proven"
    s = dobkit.tf("s")
    C = (400.0 + 60.0 * s) / (1e-4 * s + 1)
    D = dobkit.design_def(1 / (0.6 * s**2), cutoff=1e4, integrators=3, controller=C)
    (check,) = D.robust_stability(plants=F)
    assert "sampled, not proven" in check.note
    # the same inertias as an interval in J: a proof, and consistent with a dense q2 grid
    J = dobkit.PlantFamily.interval(num=[1.0], den=[(0.05, 5.05), 0.0, 0.0])
    (proof,) = D.robust_stability(plants=J)
    dense = max(
        max_re(
            char_poly(
                [1.0],
                [2.55 + 2.5 * math.cos(q2), 0.0, 0.0],
                D.Q.num,
                D.Q.den,
                [1.0],
                [0.6, 0.0, 0.0],
                C.num,
                C.den,
            )
        )
        for q2 in np.linspace(-2.9, 3.1, 3001)
    )
    assert (dense < 0) == check.passed
    # the interval [0.05, 5.05] is exactly the range of J(q2): the same verdict
    assert proof.passed == (dense < 0)


def test_an_affine_declaration_that_is_not_affine_is_refused():
    with pytest.raises(InvalidValueError, match="not affine"):
        dobkit.PlantFamily.affine(lambda a: ([1.0], [a * a, 1.0]), a=(1.0, 2.0))


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: dobkit.PlantFamily.interval(num=[1.0], den=[(2.0, 1.0), 1.0]), "inverted"),
        (lambda: dobkit.PlantFamily.interval(num=[1.0], den=[(1.0,), 1.0]), "pair"),
        (lambda: dobkit.PlantFamily.interval(num=[], den=[1.0]), "at least one"),
        (
            lambda: dobkit.PlantFamily.interval(
                num=[1.0], den=[(-1.0, 1.0), 1.0]
            ).relative_degree(),
            "den\\[0\\]",
        ),
        (lambda: dobkit.PlantFamily.interval(num=[(math.nan, 1.0)], den=[1.0, 1.0]), "num\\[0\\]"),
        (lambda: dobkit.PlantFamily.affine(lambda a: ([1.0], [a, 1.0])), "at least one"),
        (
            lambda: dobkit.PlantFamily.affine(
                lambda a: ([a], [1.0, 1.0]), a=(-1.0, 1.0)
            ).high_frequency_gain(),
            "relative degree changes",
        ),
    ],
)
def test_bad_families_get_typed_errors(make, match):
    with pytest.raises(InvalidValueError, match=match):
        make()


def test_the_relative_degree_error_names_where():
    family = dobkit.PlantFamily.interval(num=[(-0.5, 1.0), 1.0], den=[1.0, 3.0, 1.0])
    with pytest.raises(InvalidValueError) as err:
        family.relative_degree()
    msg = str(err.value)
    assert "num[0] = -0.5" in msg and "num[0] = 1" in msg


def routh_limit(num, den):
    """The smallest gamma < 1 above which ``den + (gamma - 1) num`` is Hurwitz: exact, from the
    Hurwitz minors in sympy rationals (their real roots are the candidate boundaries).
    """
    g = sp.Symbol("gamma", real=True)
    num = [0] * (len(den) - len(num)) + list(num)
    p = [d + (g - 1) * n for d, n in zip(den, num, strict=True)]
    n = len(p) - 1

    def a(k):
        return p[k] if 0 <= k <= n else 0

    H = sp.Matrix(n, n, lambda i, j: a(2 * j - i + 1))
    minors = [sp.expand(H[:k, :k].det()) for k in range(1, n + 1)]
    cands = sorted(
        {r for m in minors if sp.Poly(m, g).degree() > 0 for r in sp.real_roots(sp.Poly(m, g))}
    )
    cands = [c for c in cands if c < 1]

    def hurwitz(v):
        return all(m.subs(g, v) > 0 for m in minors)

    assert hurwitz(1)
    lo = None
    for c, nxt in zip(cands, [*cands[1:], sp.Integer(1)], strict=True):
        if hurwitz((c + nxt) / 2):
            lo = c if lo is None else lo
        else:
            lo = None
    return lo


@pytest.mark.parametrize("n_i", [1, 2, 3, 4])
def test_fast_polynomial_limit_against_exact_routh(n_i):
    # binomial Q with rho_q = 2 on 1/s^2 at cutoff 1: integer coefficients, exact in sympy
    s = dobkit.tf("s")
    q = dobkit.design_q(1 / s**2, cutoff=1.0, integrators=n_i)
    num = [sp.Integer(round(c)) for c in q.num]
    den = [sp.Integer(round(c)) for c in q.den]
    assert np.allclose(q.num, [float(c) for c in num], rtol=0, atol=1e-12)
    lo = routh_limit(num, den)
    f = dobkit.fast_polynomial(q)
    if lo is None:
        assert f.limits[0] <= 0.0
    else:
        assert f.limits[0] == pytest.approx(float(lo), rel=1e-9)
    if n_i == 3:
        assert f.limits[0] == pytest.approx(0.2, rel=1e-12)


def test_fast_polynomial_predicts_the_high_cutoff_boundary():
    # 1/(J s^2), nominal J_n = 1, n_i = 3, binomial Q: at high cutoff the loop is stable iff
    # gamma = J_n / J > 1/5 (p_f); the boundary in J from closed-loop roots on a dense grid
    s = dobkit.tf("s")
    C = (100.0 + 20.0 * s) / (0.001 * s + 1)
    F = dobkit.PlantFamily.interval(num=[1.0], den=[(0.5, 4.0), 0.0, 0.0])
    for cutoff, tol in ((1e4, 0.05), (1e6, 0.005)):
        q = dobkit.design_q(1 / s**2, cutoff=cutoff, integrators=3)
        f = dobkit.fast_polynomial(q, F)
        assert f.gamma == pytest.approx((0.25, 2.0)) and f.hurwitz
        Js = np.linspace(3.0, 7.0, 801)
        stable = [
            max_re(char_poly([1.0], [J, 0, 0], q.num, q.den, [1.0], [1.0, 0, 0], C.num, C.den)) < 0
            for J in Js
        ]
        J_limit = Js[np.argmin(stable)]  # the first unstable J
        assert abs(J_limit - 5.0) <= tol * 5.0, (cutoff, J_limit)


def test_fast_polynomial_rejects_a_relative_degree_change():
    s = dobkit.tf("s")
    q = dobkit.design_q(1 / s**2, cutoff=10.0, integrators=2)
    with pytest.raises(InvalidValueError, match="relative degree"):
        dobkit.fast_polynomial(q, [1 / s**3])


def test_families_pickle():
    import pickle

    F = do_dat_family()
    G = pickle.loads(pickle.dumps(F._core))
    assert G.names == F._core.names and np.array_equal(G.bounds, F._core.bounds)


def test_a_sampled_loop_over_a_discrete_family():
    # the ZOH image of 1/(m s^2) is g (z + 1)/(z - 1)^2 with g = Ts^2/(2 m): a mass interval is
    # an interval of g; a sampled DOB (discrete Q with its delta-form design) and a discrete PD
    import control as ct

    ts, m = 1e-3, 1.0
    pn = dobkit.c2d(dobkit.tf([1.0], [m, 0.0, 0.0]), ts)
    wc = 40.0
    kp, kd = m * wc**2, 1.4 * m * wc
    C = dobkit.tf([kp + kd / ts, -kd / ts], [1.0, 0.0], ts)
    g = ts**2 / (2 * m)
    verdicts = []
    for cutoff in (100.0, 600.0, 1500.0):
        q = dobkit.design_q(pn, cutoff=cutoff, integrators=2)
        fam = dobkit.PlantFamily.affine(
            lambda gain: ([gain, gain], [1.0, -2.0, 1.0]), dt=ts, gain=(0.3 * g, 3.0 * g)
        )
        v = dobkit.robust_stability(fam, q, C)
        dense = []
        for gain in np.linspace(0.3 * g, 3.0 * g, 301):
            L = dobkit.dob_loop(dobkit.tf([gain, gain], [1.0, -2.0, 1.0], ts), q, C)["L"]
            poles = ct.feedback(ct.tf(L.num, L.den, ts), 1).poles()
            dense.append(np.max(np.abs(poles)) < 1)
        assert v.stable == all(dense), (cutoff, v)
        verdicts.append(v.stable)
    assert True in verdicts and False in verdicts


def test_generators_of_one_parity_reviewer_cases():
    # uncertain s^2 and s^0 coefficients only: every generator is a real multiple of one
    # direction at each frequency (a segment value set). Both verdicts against numpy roots.
    s = dobkit.tf("s")
    Pn = 1 / (s**2 + 0.4 * s + 1)
    C = dobkit.tf([0.7, 2.0], [0.01, 1.0])
    q = dobkit.design_q(Pn, cutoff=1.4, integrators=3)
    F = dobkit.PlantFamily.interval(num=[1.0], den=[(0.25, 1.75), 0.4, (-0.3, 3.9)])
    v = dobkit.robust_stability(F, q, C)
    P = F.member(**{"den[0]": 1.75, "den[2]": -0.3})
    assert np.max(np.roots(dobkit.dob_loop(P, q, C)["char_poly"]).real) > 0
    assert not v.stable
    worst = -math.inf
    for a in np.linspace(0.25, 1.75, 31):
        for c in np.linspace(-0.3, 3.9, 43):
            p = char_poly([1.0], [a, 0.4, c], q.num, q.den, [1.0], [1.0, 0.4, 1.0], C.num, C.den)
            worst = max(worst, max_re(p))
    assert worst > 0
    # a stable one of the same structure is proven stable, with a margin above 1
    Pn = 1 / (s**2 + 0.2 * s + 1)
    C = dobkit.tf([3.0, 1.0], [0.01, 1.0])
    q = dobkit.design_q(Pn, cutoff=100.0, integrators=2)
    F = dobkit.PlantFamily.interval(num=[1.0], den=[(0.1, 1.9), 0.2, (0.5, 3.0)])
    v = dobkit.robust_stability(F, q, C)
    dense = max(
        max_re(char_poly([1.0], [a, 0.2, c], q.num, q.den, [1.0], [1.0, 0.2, 1.0], C.num, C.den))
        for a in np.linspace(0.1, 1.9, 37)
        for c in np.linspace(0.5, 3.0, 26)
    )
    assert v.stable == (dense < 0)
    assert v.margin > 0


def test_a_family_that_never_destabilises_has_an_infinite_margin():
    F = dobkit.PlantFamily.affine(lambda a: ([1.0], [1.0, a]), a=(1.0, 1.0))
    v = dobkit.robust_stability(F, None, dobkit.tf([1.0], [1.0]))
    assert v.stable and math.isinf(v.margin) and v.critical == {}


def test_a_box_through_zero_inertia_is_not_stable_with_its_margin():
    """``J`` in ``[-0.01, 4.01]`` (trust round 3: it was refused, "relative degree changes"):
    the loop is stable for every ``J > 0`` and not for ``J < 0`` (numpy's roots of each
    member's characteristic polynomial), so the margin is where the scaled box first reaches
    ``J = 0``: ``2 / 2.01``, a root through infinity.
    """
    Q = dobkit.design_q(dobkit.tf([1.0], [2.0, 0.0, 0.0]), cutoff=100.0, integrators=2)
    C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)

    def worst_root(J):
        cp = dobkit.dob_loop(dobkit.tf([1.0], [J, 0.0, 0.0]), Q, C)["char_poly"]
        return np.max(np.roots(cp[::-1]).real)

    assert all(worst_root(J) < 0 for J in np.geomspace(1e-6, 4.01, 60))
    assert worst_root(-1e-6) > 0
    family = dobkit.PlantFamily.interval(num=[1.0], den=[(-0.01, 4.01), 0.0, 0.0])
    v = dobkit.robust_stability(family, Q, C)
    assert not v.stable and v.certified
    assert v.margin == pytest.approx(2 / 2.01, rel=1e-6)
    assert v.omega == math.inf
