"""The DEF loop (eqs. 1-3, 13-17), internal stability and the feedback form (eqs. 24-30)."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
import sympy as sp

import dobkit

P, Pn, Q, C = sp.symbols("P P_n Q C")
y, u, ua, dh, r, d, xi = sp.symbols("y u u_a dhat r d xi")


def solve_loop(with_controller: bool) -> sp.Expr:
    """Y in terms of (u_a or r), d, xi from the block equations of Figs. 1-2 (our signs)."""
    eqs = [
        sp.Eq(y, P * (u + d)),  # plant sees u + d
        sp.Eq(u, ua - dh),  # u = u_a - d_hat
        sp.Eq(dh, Q / Pn * (y + xi) - Q * u),  # d_hat = Q P_n^-1 y_m - Q u, y_m = y + xi
    ]
    if with_controller:
        eqs.append(sp.Eq(ua, C * (r - y - xi)))  # u_a = C (r - y_m)
        sol = sp.solve(eqs, [y, u, ua, dh], dict=True)[0]
    else:
        sol = sp.solve(eqs, [y, u, dh], dict=True)[0]
    return sp.simplify(sol[y])


def test_eqs_1_to_3_and_13_14_symbolically():
    Y = solve_loop(False)
    den = Q * (P - Pn) + Pn
    assert sp.simplify(sp.diff(Y, ua) - P * Pn / den) == 0  # eq. (1)
    assert sp.simplify(sp.diff(Y, d) - P * Pn * (1 - Q) / den) == 0  # eq. (2)
    # eq. (3) with y_m = y + xi: the printed +PQ/(...) lacks the minus sign
    assert sp.simplify(sp.diff(Y, xi) + P * Q / den) == 0
    # eqs. (13), (14) and S + T = 1; eqs. (4)-(6) at P = P_n
    T13, S14 = Q * P / den, Pn * (1 - Q) / den
    assert sp.simplify(T13 + S14 - 1) == 0
    assert sp.simplify((sp.diff(Y, ua) - P).subs(Pn, P)) == 0  # eq. (4): separation
    assert sp.simplify((sp.diff(Y, xi) + Q).subs(Pn, P)) == 0  # eq. (6), our sign


def test_eqs_15_to_17_symbolically():
    Y = solve_loop(True).subs(Pn, P)
    assert sp.simplify(sp.diff(Y, r) - P * C / (1 + P * C)) == 0  # eq. (15)
    assert sp.simplify(sp.diff(Y, d) - P * (1 - Q) / (1 + P * C)) == 0  # eq. (16)
    T17 = (P * C + Q) / (1 + P * C)
    assert sp.simplify(sp.diff(Y, xi) + T17) == 0  # eq. (17), our sign: H_xiy = -T
    assert sp.simplify(T17 - (P * C / (1 + P * C) + Q / (1 + P * C))) == 0


def designs():
    s = dobkit.tf("s")
    m = 2.0
    yield "mass 1/(ms)", 1 / (m * s), dict(cutoff=50.0), 40.0 * (1 + 5 / s)
    yield (
        "stage 1/(ms^2)",
        1 / (m * s**2),
        dict(cutoff=200.0, integrators=2, prototype="butterworth"),
        4000.0 * (s / 20 + 1) / (s / 400 + 1),
    )
    yield (
        "non-minimum phase",
        dobkit.tf([-1.0, 1.0], [1.0, 3.0, 2.0]),
        dict(cutoff=0.5, integrators=1),
        dobkit.tf([0.2, 0.1], [1.0, 0.0]),
    )


@pytest.mark.parametrize(("name", "Pn_", "kw", "C_"), list(designs()), ids=lambda v: str(v)[:20])
@pytest.mark.parametrize("mismatch", [1.0, 0.6, 1.7])
def test_loop_tfs_match_the_symbolic_solution(name, Pn_, kw, C_, mismatch):
    Qf = dobkit.design_q(Pn_, **kw)
    Ptrue = Pn_ * mismatch * dobkit.tf([1.0], [0.002, 1.0])  # gain error and a parasitic pole
    Ysym = solve_loop(True)
    loop = dobkit.dob_loop(Ptrue, Qf, C_)
    for sv in (0.37j, 2.1j + 0.4, 17.0j):
        vals = {P: Ptrue(sv), Pn: Pn_(sv), Q: Qf(sv), C: C_(sv)}
        for key, var in (("H_ry", r), ("H_dy", d), ("H_xiy", xi)):
            want = complex(sp.diff(Ysym, var).subs(vals))
            got = loop[key](sv)
            assert abs(got - want) <= 1e-9 * max(abs(want), 1e-12), (key, sv)
        assert abs(loop["S"](sv) + loop["T"](sv) - 1) <= 1e-9
        assert abs(loop["S"](sv) - loop["H_dy"](sv) / Ptrue(sv)) <= 1e-9 * abs(loop["S"](sv))


def test_separation_property_and_python_control_interconnection():
    s = dobkit.tf("s")
    m, tau, kp, ki = 2.0, 1e-2, 40.0, 200.0
    Pn_ = 1 / (m * s)
    Qf = dobkit.design_q(Pn_, cutoff=1 / tau)
    D = dobkit.design_def(Pn_, cutoff=1 / tau)
    assert D.closed_loop()["H_ry"].allclose(Pn_.minreal(), rtol=1e-12)  # eq. (4)
    C_ = kp + ki / s
    loop = dobkit.DefDesign(Pn_, Qf, C_).closed_loop()
    Tc = (Pn_ * C_).feedback().minreal()
    assert loop["H_ry"].allclose(Tc, rtol=1e-10)  # eq. (15)
    # python-control: the same loop from named blocks, at well-scaled tau
    Ptrue = Pn_ * 1.3
    blocks = [
        ct.tf(Ptrue.num, Ptrue.den, inputs="up", outputs="y"),
        ct.summing_junction(inputs=["u", "d"], output="up"),
        ct.summing_junction(inputs=["y", "xi"], output="ym"),
        ct.tf(Qf.QPn_inv(Pn_).num, Qf.QPn_inv(Pn_).den, inputs="ym", outputs="a"),
        ct.tf(Qf.num, Qf.den, inputs="u", outputs="b"),
        ct.summing_junction(inputs=["a", "-b"], output="dhat"),
        ct.summing_junction(inputs=["r", "-ym"], output="e"),
        ct.tf(C_.num, C_.den, inputs="e", outputs="ua"),
        ct.summing_junction(inputs=["ua", "-dhat"], output="u"),
    ]
    sys_ = ct.interconnect(blocks, inputs=["r", "d", "xi"], outputs=["y"])
    ours = dobkit.dob_loop(Ptrue, Qf, C_)
    w = np.logspace(-1, 3, 25)
    resp = ct.frequency_response(sys_, w)
    for j, key in enumerate(("H_ry", "H_dy", "H_xiy")):
        theirs = np.asarray(resp.complex)[0, j, :]
        np.testing.assert_allclose(ours[key].frequency_response(w), theirs, rtol=1e-8)


@pytest.mark.parametrize("mass_ratio", [0.05, 0.3, 1.0, 3.0, 20.0])
def test_internal_stability_from_an_independent_characteristic_polynomial(mass_ratio):
    s_ = sp.Symbol("s")
    m, tau = 2.0, 1e-2
    Pn_ = dobkit.tf([1.0], [m, 0.0, 0.0])
    Qf = dobkit.design_q(Pn_, cutoff=1 / tau, integrators=2, prototype="butterworth")
    C_ = dobkit.tf([0.05 * 4000, 4000.0], [1 / 400, 1.0])
    Ptrue = dobkit.tf([1.0], [m * mass_ratio, 0.0, 0.0])
    D = dobkit.DefDesign(Pn_, Qf, C_)
    # independent: the determinant of the polynomial loop equations in sympy
    poly = lambda c: sum(sp.Rational(float(v)) * s_**k for k, v in enumerate(c[::-1]))  # noqa: E731
    K = Qf.QPn_inv(Pn_)
    Np, Dp = poly(Ptrue.num), poly(Ptrue.den)
    Nc, Dc = poly(C_.num), poly(C_.den)
    Na, Da = poly(K.num), poly(K.den)
    Nq, Dq = poly(Qf.num), poly(Qf.den)
    M = sp.Matrix(
        [  # unknowns y, u, u_a, a (= K y_m), b (= Q u)
            [Dp, -Np, 0, 0, 0],
            [Nc, 0, Dc, 0, 0],
            [-Na, 0, 0, Da, 0],
            [0, -Nq, 0, 0, Dq],
            [0, 1, -1, 1, -1],
        ]
    )
    charp = sp.Poly(sp.expand(M.det()), s_)
    # roots of the independent polynomial (float coefficients of the exact determinant)
    roots = np.roots([float(c) for c in charp.all_coeffs()])
    assert D.is_internally_stable(Ptrue) == bool(np.all(roots.real < 0))
    got = np.roots(dobkit.dob_loop(Ptrue, Qf, C_)["char_poly"])
    # same polynomial up to the common factor F shared by K and Q in the realisation
    assert np.max(got.real) == pytest.approx(np.max(roots.real), rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("tau", [1e-5, 1e-3, 1e-1, 1.0, 1e2])
def test_feedback_form_eq26_eq30(tau):
    m = 2.0
    K, pre = dobkit.feedback_form(dobkit.design_q(([1.0], [m, 0.0]), cutoff=1 / tau))
    assert K.num.size == 1 and K.den.size == 1 and K.dcgain() == pytest.approx(m / tau, rel=1e-14)
    # prefilter P_n Q^-1 = (tau s + 1)/(m s) (eq. 68 with M = m)
    assert pre.coefficient_error(dobkit.tf([tau, 1.0], [m, 0.0])) <= 1e-14
    Q29 = dobkit.design_q(
        ([1.0], [m, 0.0, 0.0]), cutoff=1 / tau, integrators=2, prototype="butterworth"
    )
    K30, _ = dobkit.feedback_form(Q29)
    assert K30.coefficient_error(dobkit.tf([2 * m * tau, m], [tau**3, 2 * tau**2])) <= 1e-13
    with pytest.raises(dobkit.InvalidValueError, match="rho_q = rho_p"):
        dobkit.feedback_form(dobkit.design_q(([1.0], [m, 0.0]), cutoff=1 / tau, relative_degree=2))


def test_design_def_checks_and_plot():
    s = dobkit.tf("s")
    D = dobkit.design_def(
        1 / (2.0 * s**2),
        cutoff=100.0,
        integrators=2,
        prototype="butterworth",
        controller=2000.0 * (s / 10 + 1) / (s / 300 + 1),
    )
    checks = {c.name: c for c in D.checks()}
    assert checks["exact integrators of 1/(1 - Q)"].passed
    # ||Q|| of eq. (29) in closed form: |Q|^2 = (1 + 4x)/(1 + x^3) is stationary where
    # 8 x^3 + 3 x^2 - 4 = 0 (derived in tests/test_peak_gain.py::test_eq29_peaks_closed_form)
    x = max(r.real for r in np.roots([8.0, 3.0, 0.0, -4.0]) if abs(r.imag) < 1e-12)
    assert checks["||Q||inf"].value == pytest.approx(np.sqrt((1 + 4 * x) / (1 + x**3)), rel=1e-12)
    assert checks["internal stability (max Re root of the loop)"].passed
    assert "peak separation 1 - Q vs S_c" in checks
    assert "pass" in D.report()
    import matplotlib

    matplotlib.use("Agg")
    fig = D.plot()
    assert len(fig.axes) == 1


def test_robust_stability_against_closed_forms():
    # P_n = 1/(m s), Q = 1/(tau s + 1), C = kp; true plants 1/(m_t s). The loop polynomial is
    # Delta = m_t tau s^2 + (m + kp tau) s + kp (derived from the module docs' formula).
    m, tau, kp = 2.0, 1e-2, 30.0
    s = dobkit.tf("s")
    D = dobkit.design_def(1 / (m * s), cutoff=1 / tau, controller=kp)
    masses = [0.1, 0.5, 1.0, 2.0, 8.0, 40.0]
    family = [1 / (mt * s) for mt in masses]
    margins = [-np.max(np.roots([mt * tau, m + kp * tau, kp]).real) for mt in masses]
    (check,) = D.robust_stability(plants=family)
    assert check.passed and check.value == pytest.approx(min(margins), rel=1e-9)
    assert f"'index': {int(np.argmin(margins))}" in check.note
    (box,) = D.robust_stability(
        plants=lambda mt: 1 / (mt * s), parameters={"mt": (0.1, 40.0)}, grid=5
    )
    # the function is affine in m_t: a proof. Delta is Hurwitz for every m_t > 0 and loses
    # its leading coefficient at m_t = 0, which the box scaled about its centre 20.05 by
    # r = 20.05 / 19.95 reaches
    assert box.passed and "edge theorem" in box.note
    assert box.value == pytest.approx(20.05 / 19.95, rel=1e-9)
    # small gain: ||W T|| = |W| ||T||
    T = D.closed_loop()["T"]
    for w in (0.3, 3.0):
        (sg,) = D.robust_stability(W=w)
        assert sg.value == pytest.approx(w * dobkit.peak_gain(T)[0], rel=1e-12)
        assert sg.passed == (w * dobkit.peak_gain(T)[0] < 1)


def test_stable_cutoff_interval_against_routh_hurwitz():
    # True plants 1/(m_t s (eps s + 1)): Delta = m_t eps tau s^3 + m_t tau s^2 + (m + kp tau) s
    # + kp, Hurwitz iff tau > eps - m/kp (Routh), for every m_t: cutoff < 1/(eps - m/kp) = 100.
    m, kp, eps = 1.0, 100.0, 0.02
    s = dobkit.tf("s")
    plants = [1 / (mt * s * (eps * s + 1)) for mt in (0.5, 1.0, 2.0)]
    grid = np.logspace(0, 3, 31)
    ((lo, hi),) = dobkit.stable_cutoffs(1 / (m * s), plants, grid, controller=kp)
    # the grid only seeds the search: the boundary itself, from its stable side
    assert lo == grid[0] and hi == pytest.approx(1 / (eps - m / kp), rel=1e-6) and hi < 100
