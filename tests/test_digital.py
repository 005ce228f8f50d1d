"""The digital DOB: discrete Q design in the delta operator and structure-keeping c2d.

References are independent of dobkit's construction: sympy solves the discrete design's
linear conditions directly in z (numerator coefficients such that ``(z - 1)^n_i`` divides
``F - Num`` and ``N_u`` divides ``Num``), mpmath does the same in 50 digits for the accuracy
target, and scipy's ``cont2discrete`` checks the Tustin and ZOH images where it is accurate.
"""

from __future__ import annotations

import itertools
import pickle

import mpmath as mp
import numpy as np
import pytest
import scipy.signal as sig
import sympy as sp
from mp_reference import coefficients, mp_response

import dobkit
from dobkit import InvalidValueError, ObservabilityError, TimebaseError, UnstableError
from dobkit import signals as sg

from helpers import run_isolated

Z = sp.symbols("z")


def sympy_q(plant_num, plant_den, z_poles, n_i, rho_q=None, delay=0):
    """The discrete Q of eqs. (18)-(22) in z, solved as linear conditions in sympy.

    ``Q = Num / F`` with ``F = prod (z - p) / prod (1 - p)`` (so ``F(1) = 1``), ``deg Num =
    n_q - rho_q``; conditions: ``F - Num = 0 (mod (z - 1)^n_i)`` and ``Num(z_u) = 0`` for each
    plant zero on or outside the unit circle. Returns ``(Q, N_u zeros, rho_q)``.
    """
    num = sp.Poly(plant_num, Z)
    den = sp.Poly(plant_den, Z) * sp.Poly(Z, Z) ** delay
    zeros = sp.roots(num, Z, multiple=True)
    unstable = [r for r in zeros if sp.Abs(sp.N(r, 30)) >= 1 - sp.Rational(1, 10**8)]
    rho_p = den.degree() - num.degree()
    rho_q = rho_p if rho_q is None else rho_q
    n_q = n_i + rho_q + len(unstable) - 1
    assert len(z_poles) == n_q
    f = sp.prod([(Z - p) / (1 - p) for p in z_poles])
    m = n_q - rho_q
    b = sp.symbols(f"b0:{m + 1}")
    numq = sum(b[k] * Z**k for k in range(m + 1))
    eqs = [sp.diff(f - numq, Z, k).subs(Z, 1) for k in range(n_i)]
    eqs += [numq.subs(Z, r) for r in unstable]
    sol = sp.solve(eqs, b, dict=True)[0]
    return sp.simplify(numq.subs(sol) / f), unstable, rho_q


def zoh_1_over_s(k, ts):
    """Exact ZOH images (ascending powers of z dropped: sympy expressions) of 1/s^k."""
    return {
        1: (ts, Z - 1),
        2: (ts**2 * (Z + 1) / 2, (Z - 1) ** 2),
        3: (ts**3 * (Z**2 + 4 * Z + 1) / 6, (Z - 1) ** 3),
    }[k]


def as_dobkit(num, den, ts):
    n = [float(c) for c in sp.Poly(num, Z).all_coeffs()]
    d = [float(c) for c in sp.Poly(den, Z).all_coeffs()]
    return dobkit.tf(n, d, float(ts))


def check_against(q, qs, points):
    f = sp.lambdify(Z, qs, "mpmath")
    for z in points:
        want = complex(f(mp.mpc(z)))
        assert abs(q(z) - want) <= 1e-11 * abs(want), (z, q(z), want)


POINTS = [np.exp(1j * t) for t in (1e-3, 0.2, 1.0, 2.9)] + [0.3 + 0.1j]


@pytest.mark.parametrize("n_i", [1, 2, 3])
@pytest.mark.parametrize("k", [1, 2, 3])
def test_design_matches_the_sympy_solution(k, n_i):
    ts, m = sp.Rational(1, 1000), sp.Rational(3, 2)
    num, den = zoh_1_over_s(k, ts)
    num = num / m
    plant = as_dobkit(num, den, ts)
    probe = dobkit.design_q(plant, cutoff=1.0, integrators=n_i)
    zp = [sp.Rational(9, 10) + sp.Rational(j, 100) for j in range(probe.order)]
    qs, unstable, rho_q = sympy_q(num, den, zp, n_i)
    q = dobkit.design_q(plant, integrators=n_i, z_poles=[float(p) for p in zp])
    assert q.order == probe.order and q.relative_degree == rho_q == 1
    assert q.n_u == len(unstable)  # the sampling zero outside: none, -1, -2 - sqrt 3
    assert q.var == "delta" and q.dt == float(ts)
    check_against(q, qs, POINTS)
    # the identities, symbolically on the sympy solution
    one_minus = sp.Poly(sp.numer(sp.together(1 - qs)), Z)
    assert sp.roots(one_minus, Z).get(sp.Integer(1), 0) == n_i
    assert qs.subs(Z, 1) == 1
    for r in unstable:
        assert sp.simplify(sp.numer(sp.together(qs)).subs(Z, r)) == 0
    # ... and on dobkit's: exact in the coefficients as stored
    assert q.one_minus_q().zeros_at_dc == n_i
    assert q.dcgain() == 1.0
    block = q.QPn_inv(plant)
    assert block.is_proper() and block.is_stable()


def test_non_minimum_phase_discrete_plant():
    # P(z) = (z - 3/2)(z + 1/2) / ((z - 1/2)(z - 4/5)(z - 3/10)): the zero at 3/2 into N_u
    ts = sp.Rational(1, 100)
    num = (Z - sp.Rational(3, 2)) * (Z + sp.Rational(1, 2))
    den = (Z - sp.Rational(1, 2)) * (Z - sp.Rational(4, 5)) * (Z - sp.Rational(3, 10))
    plant = as_dobkit(sp.expand(num), sp.expand(den), ts)
    for n_i in (1, 2):
        zp = [sp.Rational(6, 10) + sp.Rational(j, 50) for j in range(n_i + 1)]
        qs, unstable, _ = sympy_q(num, den, zp, n_i)
        assert unstable == [sp.Rational(3, 2)]
        q = dobkit.design_q(plant, integrators=n_i, z_poles=[float(p) for p in zp])
        assert q.n_u == 1 and q.order == n_i + 1
        check_against(q, qs, POINTS)
        assert abs(q(1.5)) <= 1e-13
        block = q.QPn_inv(plant)
        assert block.is_proper() and block.is_stable()


def test_computation_delay_raises_the_relative_degree():
    ts = sp.Rational(1, 1000)
    num, den = zoh_1_over_s(1, ts)
    plant = as_dobkit(num, den, ts)
    for d in (1, 2):
        zp = [sp.Rational(8, 10) + sp.Rational(j, 100) for j in range(2 + 1 + d - 1)]
        qs, _, rho_q = sympy_q(num, den, zp, 2, delay=d)
        q = dobkit.design_q(plant, integrators=2, delay=d, z_poles=[float(p) for p in zp])
        assert q.relative_degree == rho_q == 1 + d and q.delay == d
        check_against(q, qs, POINTS)
        # Q (P_n z^-d)^-1 is causal and stable
        block = q.QPn_inv(plant)
        assert block.is_proper() and block.is_stable()
        assert q.nominal.relative_degree == 1 + d


def test_prototype_poles_are_mapped_exactly():
    ts, w = 1e-4, 2 * np.pi * 300
    plant = dobkit.c2d(dobkit.tf([1.0], [2.0, 0.0, 0.0]), ts)
    for proto in ("binomial", "butterworth"):
        q = dobkit.design_q(plant, cutoff=w, integrators=2, prototype=proto)
        qc = dobkit.design_q(
            dobkit.tf([1.0], [2.0, 0.0, 0.0]), cutoff=w, integrators=2, prototype=proto
        )
        want = np.exp(qc.design_poles * ts)
        got = q.design_poles
        assert np.max(np.abs(np.sort_complex(got) - np.sort_complex(want))) <= 1e-14


def mp_one_minus_q(z_poles, n_i, w_u, theta):
    """|1 - Q(e^{j theta})| in 50 digits for the design with these poles and N_u zeros.

    In w = z - 1: F(w) = prod (w + a_p) / prod a_p with a_p = 1 - z_p; Num(w) = sum b_k w^k
    with b_k = F_k for k < n_i and Num(w_u) = 0 for each N_u zero (a linear solve).
    """
    with mp.workdps(50):
        coeffs = [mp.mpf(1)]
        for a in (1 - p for p in z_poles):
            nxt = [mp.mpf(0)] * (len(coeffs) + 1)
            for i, c in enumerate(coeffs):
                nxt[i] += c * a
                nxt[i + 1] += c
            coeffs = nxt
        scale = coeffs[0]
        f = [c / scale for c in coeffs]
        m = n_i + len(w_u)
        b = f[:n_i] + [mp.mpf(0)] * len(w_u)
        if w_u:
            a_mat = mp.matrix([[wu ** (n_i + j) for j in range(len(w_u))] for wu in w_u])
            rhs = mp.matrix([-sum(f[k] * wu**k for k in range(n_i)) for wu in w_u])
            sol = mp.lu_solve(a_mat, rhs)
            b[n_i:] = [sol[j] for j in range(len(w_u))]
        w = mp.expj(theta) - 1
        fw = sum(c * w**k for k, c in enumerate(f))
        nw = sum(c * w**k for k, c in enumerate(b[:m]))
        return abs((fw - nw) / fw)


@pytest.mark.parametrize("x", [1e-4, 1e-3, 1e-2, 1e-1, 1.0])
def test_one_minus_q_at_1hz_to_1e_9(x):
    """Item 3's target: |1 - Q| at 1 Hz within 1e-9 of the exact design, orders 1-8."""
    w = 2 * np.pi * 1e3
    ts = x / w
    plants = [
        (dobkit.tf([ts], [1.0, -1.0], ts), []),  # ZOH of 1/s: orders n_i
        (dobkit.tf([ts * ts / 2, ts * ts / 2], [1.0, -2.0, 1.0], ts), [mp.mpf(-2)]),  # 1/s^2
    ]
    worst = 0.0
    for plant, w_u in plants:
        for n_i in range(1, 9):
            q = dobkit.design_q(plant, cutoff=w, integrators=n_i)
            if q.order > 8:
                continue
            z_poles = [mp.exp(mp.mpf(-w) * mp.mpf(ts))] * q.order
            want = mp_one_minus_q(z_poles, n_i, w_u, mp.mpf(2 * np.pi * ts))
            got = abs(q.one_minus_q().frequency_response([2 * np.pi])[0])
            worst = max(worst, float(abs(got - want) / want))
    assert worst <= 1e-9, worst


@pytest.mark.parametrize("method", ["zoh", "tustin"])
@pytest.mark.parametrize("n_i", [1, 2, 3, 4])
def test_c2d_keeps_the_integrators(method, n_i):
    ts, w = 1e-5, 2 * np.pi * 1e3
    qc = dobkit.design_q(dobkit.tf([1.0], [1.0, 0.0, 0.0]), cutoff=w, integrators=n_i)
    qd = dobkit.c2d(qc, ts, method)
    assert isinstance(qd, dobkit.QFilter) and qd.dt == ts
    assert qd.dcgain() == 1.0
    assert qd.one_minus_q().zeros_at_dc == n_i
    # the low-frequency slope of |1 - Q| is n_i decades per decade
    mag = np.abs(qd.one_minus_q().frequency_response([1.0, 10.0]))
    assert abs(np.log10(mag[1] / mag[0]) - n_i) <= 1e-3
    # per-block ZOH of Q keeps one zero only (the failure this fixes)
    block = dobkit.c2d(dobkit.tf(qc.num, qc.den), ts)
    one_minus = 1 - block
    mag = np.abs(one_minus.frequency_response([1.0, 10.0]))
    if n_i > 1:
        assert np.log10(mag[1] / mag[0]) < n_i - 0.5
    assert pickle.loads(pickle.dumps(qd)).allclose(qd, rtol=0.0)
    assert qd.QPn_inv(qd.nominal).is_stable()


def test_c2d_tustin_and_zoh_match_scipy_where_scipy_is_accurate():
    ts, w = 1e-3, 100.0  # Ts * cutoff = 0.1: well-scaled z coefficients
    p = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    qc = dobkit.design_q(p, cutoff=w, integrators=2, prototype="butterworth")
    qt = dobkit.c2d(qc, ts, "tustin")
    nz, dz, _ = sig.cont2discrete((qc.num, qc.den), ts, method="bilinear")
    want = dobkit.tf(np.ravel(nz), dz, ts)
    assert qt.allclose(want, rtol=1e-10)
    qz = dobkit.c2d(qc, ts, "zoh")
    # the ZOH nominal: the closed form Ts^2 (z + 1) / (4 (z - 1)^2) to rounding; scipy's
    # cont2discrete (through eigenvalues) is itself off by ~1e-8 here
    exact = dobkit.tf([ts * ts / 4, ts * ts / 4], [1.0, -2.0, 1.0], ts)
    assert qz.nominal.allclose(exact, rtol=1e-14)
    nz, dz, _ = sig.cont2discrete(([1.0], [2.0, 0.0, 0.0]), ts, method="zoh")
    assert qz.nominal.allclose(dobkit.tf(np.trim_zeros(np.ravel(nz), "f"), dz, ts), rtol=1e-7)
    # ZOH: Q's poles are the continuous design's mapped by z = exp(p Ts)
    assert np.allclose(
        np.sort_complex(qz.design_poles),
        np.sort_complex(np.exp(qc.design_poles * ts)),
        rtol=1e-14,
        atol=0,
    )


def test_delta_form_round_trips():
    g = dobkit.tf([1.0, -0.5], [1.0, -1.5, 0.56], 0.1)
    d = g.to_delta()
    assert d.var == "delta" and g.var == "z"
    np.testing.assert_allclose(d.num, g.num, rtol=1e-15)
    np.testing.assert_allclose(d.delta_den, [0.01, 0.05, 0.06], rtol=1e-14)
    again = dobkit.TransferFunction(d.delta_num, d.delta_den, 0.1, var="delta")
    assert again.allclose(g) and eval(repr(d), vars(dobkit)).allclose(g)
    assert pickle.loads(pickle.dumps(d)).var == "delta"
    assert d.to_control().dt == 0.1


def test_bad_input():
    ts = 1e-3
    p2 = dobkit.tf([ts * ts / 2, ts * ts / 2], [1.0, -2.0, 1.0], ts)
    with pytest.raises(UnstableError, match=r"z = -0\.99999"):
        dobkit.design_q(p2, cutoff=100.0, integrators=2, unstable_zeros=[])
    cont = dobkit.tf([1.0], [1.0, 0.0])
    with pytest.raises(TimebaseError, match="delay = 1"):
        dobkit.design_q(cont, cutoff=1.0, delay=1)
    with pytest.raises(TimebaseError, match="z-plane poles"):
        dobkit.design_q(cont, z_poles=[0.5])
    with pytest.raises(UnstableError, match="inside the unit circle"):
        dobkit.design_q(dobkit.tf([ts], [1.0, -1.0], ts), z_poles=[1.2])
    with pytest.raises(InvalidValueError, match="not both"):
        dobkit.design_q(p2, prototype="binomial", z_poles=[0.5])
    with pytest.raises(ObservabilityError, match="z = 1"):
        dobkit.design_q(dobkit.tf([ts, -ts], [1.0, -1.0, 0.25], ts), cutoff=10.0)
    qc = dobkit.design_q(dobkit.tf([1.0], [1.0, 0.0, 0.0]), cutoff=100.0, integrators=2)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InvalidValueError, match="Ts"):
            dobkit.c2d(qc, bad)
    qd = dobkit.c2d(qc, ts)
    with pytest.raises(TimebaseError, match="already discrete"):
        dobkit.c2d(qd, ts)
    with pytest.raises(TimebaseError, match="timebase"):
        qd.QPn_inv(dobkit.c2d(dobkit.tf([1.0], [1.0, 0.0, 0.0]), 2 * ts))
    with pytest.raises(TimebaseError, match="delta"):
        dobkit.TransferFunction([1.0], [1.0, 1.0], var="delta")
    with pytest.raises(InvalidValueError, match="var"):
        dobkit.TransferFunction([1.0], [1.0, 1.0], 0.1, var="w")
    with pytest.raises(TimebaseError):
        dobkit.Uido.from_def(qd, qd.nominal)


@pytest.mark.parametrize("delay", [0, 12])
def test_sampled_loop_against_python_control(delay):
    """Eqs. (1)-(17) in z against the block diagram solved exactly; internal stability against
    python-control's interconnection.
    """
    import control as ct

    ts = 1e-3  # Ts * cutoff = 0.1: z coefficients python-control can use
    P = dobkit.c2d(dobkit.tf([1.0], [2.0, 0.0, 0.0]), ts)
    C = dobkit.tf([20.0 + 8.0 / ts, -8.0 / ts], [1.0, 0.0], ts)  # PD: kp + kd (z - 1)/(Ts z)
    Q = dobkit.design_q(P, cutoff=100.0, integrators=2)
    true = P * dobkit.tf([1.0], [1.0] + [0.0] * delay, ts)  # P z^-delay, the design ignores it
    loop = dobkit.dob_loop(true, Q, C)
    assert loop["dt"] == ts
    ref = ct.interconnect(
        [
            ct.tf(true.num, true.den, ts, inputs="v", outputs="y"),
            ct.tf(C.num, C.den, ts, inputs="e", outputs="ua"),
            ct.tf(Q.QPn_inv(P).num, Q.QPn_inv(P).den, ts, inputs="y", outputs="a"),
            ct.tf(Q.num, Q.den, ts, inputs="u", outputs="b"),
            ct.summing_junction(inputs=["-y"], output="e", dt=ts),  # r = 0
            ct.summing_junction(inputs=["a", "-b"], output="dhat", dt=ts),
            ct.summing_junction(inputs=["ua", "-dhat"], output="u", dt=ts),
            ct.summing_junction(inputs=["u", "d"], output="v", dt=ts),
        ],
        inputs=["d"],
        outputs=["y"],
    )
    w = np.array([0.5, 5.0, 50.0, 500.0, 2500.0])
    got = loop["H_dy"].frequency_response(w)

    # The truth: the block diagram above solved at each z in 40 digits, from each block's
    # exact coefficients. With e = -y, u = C e - (QPn_inv y - Q u) and y = T (u + d), T = P z^-d:
    # H_dy = T (1 - Q) / ((1 - Q) + T (C + QPn_inv)). Not python-control's interconnection:
    # its z-coefficient realisation is good to 2e-7 here without slycot and to 2e-5 with it
    # (slycot is not in the test extra), so it only checks internal stability below.
    def ev(g, z):
        """G at the point z, from its exact coefficients in its own variable."""
        num, den, delta = coefficients(g)
        x = (z - 1) / mp.mpf(ts) if delta else z
        n, d = ([mp.mpf(float(c)) for c in v] for v in (num, den))
        return mp.polyval(n, x) / mp.polyval(d, x)

    # the loop with 12 samples of delay is of order 18, here evaluated at 0.8 Nyquist: 2.1e-11
    # measured there, 1e-15 without the delay
    tol = 1e-13 if delay == 0 else 1e-10
    with mp.workdps(40):
        for x, g in zip(w, got, strict=True):
            z = mp.expj(mp.mpf(x) * mp.mpf(ts))
            t, c, q, qp = ev(true, z), ev(C, z), ev(Q, z), ev(Q.QPn_inv(P), z)
            exact = complex(t * (1 - q) / ((1 - q) + t * (c + qp)))
            assert abs(g - exact) <= tol * abs(exact), (x, g, exact)
            if delay == 0:
                # P = P_n: QPn_inv P = Q, and H_dy = P (1 - Q) / (1 + P C), eqs. (2), (16)
                p = ev(P, z)
                assert abs(exact - complex(p * (1 - q) / (1 + p * c))) <= 1e-14 * abs(exact)
    # internal stability: the spectral radius of the interconnection's state matrix
    radius = float(np.max(np.abs(np.linalg.eigvals(ref.A))))
    char = dobkit.TransferFunction([1.0], loop["char_poly"], ts, var="delta")
    ours = float(np.max(np.abs(char.poles())))
    assert abs(ours - radius) <= 1e-6
    assert char.is_stable() == (radius < 1) == (delay == 0)
    design = dobkit.DefDesign(P, Q, C)
    assert design.is_internally_stable(true) == (delay == 0)
    assert (design.loop_margin(true) > 0) == (delay == 0)


def test_sampled_def_design_checks():
    ts = 1e-4
    P = dobkit.c2d(dobkit.tf([1.0], [2.0, 0.0, 0.0]), ts)
    C = dobkit.tf([200.0 + 20.0 / ts, -20.0 / ts], [1.0, 0.0], ts)
    d = dobkit.design_def(P, cutoff=300.0, integrators=2, controller=C)
    checks = {c.name: c for c in d.checks()}
    assert all(c.passed for c in checks.values()), [str(c) for c in checks.values()]
    assert checks["exact integrators of 1/(1 - Q)"].value == 2
    assert checks["Q stable (max |pole|)"].limit == 1.0
    # a computation delay in the design: the default loop includes it
    d2 = dobkit.design_def(P, cutoff=300.0, integrators=2, controller=C, delay=2)
    assert d2.Q.delay == 2 and d2.closed_loop()["dt"] == ts
    assert d2.is_internally_stable()
    with pytest.raises(TimebaseError, match=r"c2d\(P"):
        dobkit.dob_loop(dobkit.tf([1.0], [2.0, 0.0, 0.0]), d.Q, C)


def sampled_servo(ts=1e-3):
    """1/(2 s^2), its ZOH image, a discrete PD and a discrete Q at 100 rad/s (n_i = 2)."""
    pc = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    p = dobkit.c2d(pc, ts)
    c = dobkit.tf([20.0 + 8.0 / ts, -8.0 / ts], [1.0, 0.0], ts)
    return pc, p, c, dobkit.design_q(p, cutoff=100.0, integrators=2)


@pytest.mark.parametrize("delay", [0, 3])
def test_sampled_loop_simulation_is_the_z_loop(delay):
    """A discrete Q and C on the continuous plant: at the sampling instants y is the z
    transfer function's response, computed here by a 50-digit recursion of its exact
    coefficients (scipy's dlsim on the z form is ~4e-8 off on this loop).
    """
    ts = 1e-3
    pc, _, c, q = sampled_servo(ts)
    loop = dobkit.Loop(pc, dob=q, controller=c, delay=delay * ts)
    assert loop.dt == ts
    t = np.arange(0, 0.3 + 1e-12, ts / 10)
    res = loop.simulate(t, d=1.0)
    h_dy = loop.transfer_functions()["H_dy"]
    want = np.array(mp_response(h_dy, np.ones(len(t[::10]))))
    assert np.max(np.abs(res.y[::10] - want)) <= 1e-12 * np.max(np.abs(want))
    # d_hat follows the constant input disturbance (n_i = 2): the DOB's purpose
    long = np.arange(0, 2.0 + 1e-12, ts)
    assert abs(loop.simulate(long, d=1.0).d_hat[-1] - 1.0) <= 1e-6


def test_delay_is_a_delay_line_on_the_grid():
    ts = 1e-3
    pc, _, c, q = sampled_servo(ts)
    t = np.arange(0, 0.05 + 1e-12, ts / 10)
    # a delay of half a sample on a grid of a tenth: the plant input is the command shifted
    half = dobkit.Loop(pc, dob=q, controller=c, delay=ts / 2).simulate(t, r=1.0)
    u, u_p = half.u, half.u_p
    np.testing.assert_array_equal(u_p[5:], u[:-5])
    assert np.all(u_p[:5] == 0.0)
    with pytest.raises(InvalidValueError, match="would do"):
        dobkit.Loop(pc, dob=q, controller=c, delay=ts / 3).simulate(t, r=1.0)
    with pytest.raises(InvalidValueError, match="whole number of samples"):
        dobkit.Loop(pc, dob=q, controller=c, delay=ts / 2).transfer_functions()
    # a continuous loop takes the same delay line; with dt= it is a sampled loop
    qc = dobkit.design_q(pc, cutoff=100.0, integrators=2)
    cont = dobkit.Loop(pc, dob=qc, controller=dobkit.pid(20.0, 0.0, 8.0, tau_f=1e-3), delay=ts)
    res = cont.simulate(t, r=1.0)
    np.testing.assert_array_equal(res.u_p[10:], res.u[:-10])
    assert cont.simulate(t, r=1.0, dt=ts).u_p[9] == 0.0
    with pytest.raises(InvalidValueError, match="delay"):
        dobkit.Loop(pc, dob=q, controller=c, delay=-1.0)


def test_discrete_blocks_refuse_a_mixed_timebase():
    ts = 1e-3
    pc, p, c, q = sampled_servo(ts)
    qc = dobkit.design_q(pc, cutoff=100.0, integrators=2)
    with pytest.raises(TimebaseError, match="c2d"):
        dobkit.Loop(pc, dob=qc, controller=c)
    with pytest.raises(TimebaseError, match="continuous"):
        dobkit.Loop(pc, dob=q, controller=dobkit.pid(20.0, 0.0, 8.0, tau_f=1e-3))
    with pytest.raises(TimebaseError):
        dobkit.Loop(p, dob=q, controller=c)  # the true plant stays continuous
    loop = dobkit.Loop(pc, dob=q, controller=c)
    t = np.arange(0, 0.01, ts / 10)
    with pytest.raises(TimebaseError, match="differs"):
        loop.simulate(t, dt=2 * ts)
    with pytest.raises(TimebaseError, match="sampled-data"):
        loop.closed_loop()


def dde_reference(K, T, t_end):
    """The solution of y'(t) = K (r(t - T) - y(t - T)), t >= T, r(t) = t, y = 0 before.

    The delayed integrator loop tracking a ramp, by the method of steps in sympy: exact
    piecewise polynomials, one per delay interval. The ramp keeps the delayed command
    continuous, so a linear interpolation of it is second-order accurate.
    """
    s = sp.symbols("s")
    pieces = [sp.Integer(0)]  # on [0, T]
    m = 1
    while m * T <= t_end:
        prev = pieces[-1].subs(s, s - T)  # y(s - T) on [mT, (m+1)T]
        start = pieces[-1].subs(s, m * T)
        pieces.append(sp.expand(start + sp.integrate(K * ((s - T) - prev), (s, m * T, s))))
        m += 1

    def y(t):
        k = min(int(t // T), len(pieces) - 1)
        return float(pieces[k].subs(s, sp.Rational(t).limit_denominator(10**12)))

    return y


@pytest.mark.parametrize("hold, order", [("zoh", 1), ("foh", 2)])
def test_continuous_delay_line_converges_to_the_delay(hold, order):
    """The continuous loop with a delay line on the grid, against the exact DDE solution.

    First order in the step with zoh, second with foh.
    """
    K, T = sp.Rational(3), sp.Rational(1, 5)
    ref = dde_reference(K, T, 1.0)
    loop = dobkit.Loop(dobkit.tf([1.0], [1.0, 0.0]), controller=dobkit.tf([3.0], [1.0]),
                       delay=0.2)  # fmt: skip
    errors = []
    for n in (200, 400, 800):
        t = np.linspace(0.0, 1.0, n + 1)
        y = loop.simulate(t, r=t, hold=hold).y
        errors.append(max(abs(y[k] - ref(t[k])) for k in range(0, n + 1, n // 20)))
    rates = [np.log2(a / b) for a, b in itertools.pairwise(errors)]
    assert all(abs(r - order) < 0.15 for r in rates), (errors, rates)
    # the exact stepping and RK4 (fine substeps) run the same delay-line model
    t = np.linspace(0.0, 1.0, 401)
    exact = loop.simulate(t, r=t, hold=hold).y
    rk4 = loop.simulate(t, r=t, hold=hold, method="rk4", substeps=8).y
    assert np.max(np.abs(exact - rk4)) <= 1e-9
    # u_p is the command of 0.2 s earlier
    res = loop.simulate(t, r=1.0)
    np.testing.assert_allclose(res.u_p[80:], res.u[:-80], rtol=0, atol=1e-15)


def test_a_tustin_q_runs_in_loops_without_spurious_poles():
    """c2d(q, Ts, "tustin") in dob_loop, DefDesign and Loop: the loop's polynomials come from
    the Tustin block, so no (z + 1) factor is shared by all of them; against the same Q given
    as a plain transfer function with its nominal (the gcd route).
    """
    ts = 1e-3
    pc = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    q = dobkit.design_q(pc, cutoff=300.0, integrators=2)
    qd = dobkit.c2d(q, ts, "tustin")
    cd = dobkit.c2d(dobkit.pid(400.0, 0.0, 60.0, tau_f=2e-3), ts, "tustin")
    nominal = dobkit.c2d(pc, ts, "tustin")  # built independently of qd
    assert qd.QPn_inv(nominal).allclose(qd.QPn_inv(qd.nominal), rtol=1e-9)
    for true in (nominal, dobkit.c2d(pc, ts)):
        ours = dobkit.dob_loop(true, qd, cd)
        gcd = dobkit.dob_loop(true, dobkit.tf(qd), cd, nominal=nominal)
        r1 = np.max(
            np.abs(dobkit.TransferFunction([1.0], ours["char_poly"], ts, var="delta").poles())
        )
        r2 = np.max(
            np.abs(dobkit.TransferFunction([1.0], gcd["char_poly"], ts, var="delta").poles())
        )
        assert abs(r1 - r2) <= 1e-9 and r1 < 1, (r1, r2)
        w = np.array([1.0, 30.0, 300.0, 2000.0])
        np.testing.assert_allclose(
            ours["H_dy"].frequency_response(w), gcd["H_dy"].frequency_response(w), rtol=1e-8
        )
    assert all(c.passed for c in dobkit.DefDesign(nominal, qd, cd).checks())
    t = np.arange(0.0, 0.05, ts / 10)
    res = dobkit.Loop(pc, dob=qd, controller=cd).simulate(t, d=1.0)
    assert np.all(np.isfinite(res.y))


def test_review_refusals():
    ts = 1e-3
    pc, _, c, q = sampled_servo(ts)
    t = np.arange(0.0, 0.01, ts / 10)
    # a delay far longer than the run: the plant never sees a command, no huge allocation
    for delay in (1e9, 1e20):
        res = dobkit.Loop(pc, dob=q, controller=c, delay=delay).simulate(t, r=1.0)
        assert np.all(res.u_p == 0.0)
    # strip_leading judges a delta-form function on its z coefficients: sampling zeros stay
    p3 = dobkit.c2d(dobkit.tf([1.0], [1.0, 0.0, 0.0, 0.0]), 1e-6)
    assert p3.var == "delta"
    kept = dobkit.tf(p3, tol=1e-12)
    assert kept.relative_degree == p3.relative_degree == 1
    assert dobkit.design_q(kept, cutoff=100.0, integrators=1).n_u == 1
    # a discrete transfer function as the prototype is refused, not read as s coefficients
    p1 = dobkit.c2d(dobkit.tf([1.0], [1.0, 0.0]), ts)
    with pytest.raises(TimebaseError, match="z_poles"):
        dobkit.design_q(p1, prototype=dobkit.c2d(dobkit.tf([1.0], [0.01, 1.0]), ts))


@pytest.mark.parametrize("delay", [1, 2, 3])
def test_qpn_inv_of_the_delayed_nominal(delay):
    """Trust round 3: ``Q.QPn_inv(Q.nominal)`` was refused for every design with a
    computation delay (``Q.nominal`` is ``P_n z^-d``). Both ``P_n`` and ``Q.nominal`` give
    ``Q (P_n z^-d)^-1``: the block times ``P_n z^-d`` is Q, in 40-digit arithmetic on the
    unit circle from the exact coefficients.
    """
    ts = 1e-3
    P = dobkit.c2d(dobkit.tf([1.0], [2.0, 0.5, 0.0]), ts)
    q = dobkit.design_q(P, cutoff=80.0, integrators=2, delay=delay)

    def at(g, z):
        d = (z - 1) / mp.mpf(ts)
        num, den = (
            mp.polyval([mp.mpf(float(c)) for c in p], d) for p in (g.delta_num, g.delta_den)
        )
        return num / den

    for plant in (P, q.nominal):
        block = q.QPn_inv(plant)
        with mp.workdps(40):
            for theta in (1e-3, 0.1, 1.0, 3.0):
                z = mp.expj(theta)
                want = at(q, z)
                got = at(block, z) * at(P, z) * z**-delay
                assert abs(got - want) <= 1e-9 * abs(want), (theta, got, want)


@pytest.mark.parametrize("method", ["zoh", "tustin"])
def test_c2d_of_a_static_gain_is_the_gain(method):
    # eq. (26): K = m / tau is a static gain; c2d used to panic on it with tustin
    K = dobkit.tf([2e4], [1.0])
    Kd = dobkit.c2d(K, 1e-3, method)
    assert Kd.dt == 1e-3
    assert list(Kd.num) == [2e4] and list(Kd.den) == [1.0]


def test_sampled_loop_with_a_proportional_controller_and_tustin():
    P = dobkit.tf([1.0], [1.0, 0.0])
    loop = dobkit.Loop(P, dob=dobkit.design_q(P, cutoff=50.0), controller=dobkit.tf([20.0], [1.0]))
    t = np.linspace(0.0, 0.5, 501)
    res = loop.simulate(t, r=sg.step(1.0), dt=1e-3, discretization="tustin")
    # a type-1 loop with the DOB's integrator: the step is tracked
    assert abs(res.y[-1] - 1.0) < 1e-3


def test_discrete_bode_grid_ends_at_nyquist():
    from dobkit.plotting import default_omega

    Ts = 1e-3
    q = dobkit.design_q(dobkit.tf([1.0], [1.0, 0.0]), cutoff=200.0)
    qz = dobkit.c2d(dobkit.tf(q), Ts, "tustin")
    for systems in ([qz], [qz, q]):
        w = default_omega(systems)
        assert w[-1] == pytest.approx(np.pi / Ts, rel=1e-12)
        assert w[0] < 200.0 / 100


@pytest.mark.parametrize("ts", [745.0, 5e-324])
def test_c2d_with_a_subnormal_state_matrix_returns(ts):
    # exp(-745) is subnormal: to_tf looped for ~1e19 iterations in ldexp; now it returns or
    # raises a dobkit error, in a child process so that a hang is a failure, not a dead run
    proc = run_isolated(
        f"""
        import dobkit
        try:
            g = dobkit.c2d(dobkit.tf([1], [1, 2, 1]), {ts!r})
            print("ok", g.dt)
        except dobkit.DobkitError as e:
            print("error", type(e).__name__)
    """,
        timeout=30.0,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split()[0] in ("ok", "error")
