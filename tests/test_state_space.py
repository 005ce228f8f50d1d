"""State space, ss <-> tf, observer placement and c2d against sympy, scipy and closed forms."""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
import scipy.signal as sig
import sympy as sp
from qfilters import binomial_den, eq18

import dobkit

from helpers import stable_poly

s = sp.Symbol("s")


def sympy_tf_of_ss(A, B, C, D) -> sp.Expr:
    """C (sI - A)^-1 B + D exactly, from the binary values of the entries."""
    R = lambda M: sp.Matrix(np.atleast_2d(M).tolist()).applyfunc(lambda v: sp.Rational(float(v)))  # noqa: E731
    A, B, C, D = R(A), R(B), R(C), R(D)
    n = A.shape[0]
    return sp.cancel(
        (C * (s * sp.eye(n) - A).adjugate() * B)[0, 0] / (s * sp.eye(n) - A).det() + D[0, 0]
    )


def to_float_tf(expr: sp.Expr) -> dobkit.TransferFunction:
    """A dobkit transfer function from an exact rational function (monic denominator)."""
    num, den = sp.fraction(sp.cancel(sp.together(expr)))
    pn, pd = sp.Poly(num, s), sp.Poly(den, s)
    lc = pd.LC()
    return dobkit.tf(
        [float(c / lc) for c in pn.all_coeffs()], [float(c / lc) for c in pd.all_coeffs()]
    )


def sympy_of_tf(g: dobkit.TransferFunction) -> sp.Expr:
    num = sum(sp.Rational(float(c)) * s**k for k, c in enumerate(g.num[::-1]))
    den = sum(sp.Rational(float(c)) * s**k for k, c in enumerate(g.den[::-1]))
    return num / den


@pytest.mark.parametrize("form", ["observer", "controller"])
@pytest.mark.parametrize("seed", range(8))
def test_canonical_forms_are_exact_realisations(form, seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 6))
    den = rng.integers(1, 9, n + 1).astype(float)
    num = rng.integers(-5, 6, int(rng.integers(1, n + 2))).astype(float)
    G = dobkit.tf(num, den)
    S = G.to_ss(form)
    assert S.nstates == n
    # The realisation's exact transfer function (sympy) equals G up to the rounding of the
    # monic normalisation (den / den[0]).
    exact = to_float_tf(sympy_tf_of_ss(S.A, S.B, S.C, S.D))
    assert exact.coefficient_error(G) <= 1e-15
    back = S.to_tf()
    assert back.allclose(G, rtol=1e-15)
    again = back.to_ss(form)  # the canonical form is read back exactly: a fixed point
    for M, N in ((again.A, S.A), (again.B, S.B), (again.C, S.C), (again.D, S.D)):
        np.testing.assert_array_equal(M, N)


def test_observer_form_is_eqs_34_to_38():
    # P_n = (b1 s + b0)/(s^3 + a2 s^2 + a1 s + a0)
    S = dobkit.tf([2.0, 3.0], [1.0, 4.0, 5.0, 6.0]).to_ss("observer")
    np.testing.assert_array_equal(S.A, [[0, 0, -6], [1, 0, -5], [0, 1, -4]])
    np.testing.assert_array_equal(S.B, [[3], [2], [0]])
    np.testing.assert_array_equal(S.C, [[0, 0, 1]])


@pytest.mark.parametrize("seed", range(10))
def test_general_ss_to_tf_against_sympy(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 6))
    A = rng.integers(-4, 5, (n, n)).astype(float)
    B = rng.integers(-3, 4, (n, 1)).astype(float)
    C = rng.integers(-3, 4, (1, n)).astype(float)
    D = rng.integers(-2, 3, (1, 1)).astype(float)
    G = dobkit.ss(A, B, C, D).to_tf()
    assert G.den.size - 1 == n  # no state is lost, even when cancellations exist
    exact = sympy_tf_of_ss(A, B, C, D)
    num_e, den_e = sp.fraction(sp.together(exact))
    # compare against the exact n-th order form: den = det(sI - A) (monic)
    charp = sp.Poly(sp.Matrix(A.tolist()).charpoly(s).as_expr(), s)
    want_num = sp.Poly(sp.cancel(exact * charp.as_expr()), s)
    want = dobkit.tf(
        [float(c) for c in want_num.all_coeffs()], [float(c) for c in charp.all_coeffs()]
    )
    assert G.coefficient_error(want) <= 1e-12, (G, want)
    del num_e, den_e


@pytest.mark.parametrize("tau", [1e-5, 1e-4, 1e-3, 1.0, 1e2])
def test_small_tau_sensitivity_keeps_its_states(tau):
    # python-control's tf -> ss (with slycot) drops the (tau s)^4 numerator at tau = 1e-4;
    # bench/bench_realisation.py measures that, here only dobkit's side is asserted.
    num = np.array([tau**4, 0, 0, 0, 0])
    den = binomial_den(tau, 4)[::-1]
    S = dobkit.tf(num, den).to_ss()
    assert S.nstates == 4
    back = S.to_tf()
    assert back.coefficient_error(dobkit.tf(num, den)) <= 1e-13
    w = np.array([0.1, 1.0, 10.0]) / tau
    # y = C x + D with D = 1: at low frequency |S| ~ (tau w)^4 is a difference of O(1) terms,
    # so the state-space response carries an absolute rounding of ~1e-16 (the realisation's).
    np.testing.assert_allclose(
        S.frequency_response(w), dobkit.tf(num, den).frequency_response(w), rtol=1e-12, atol=1e-15
    )


@pytest.mark.parametrize("bandwidth", [1.0, 1e2, 1e4, 1e5])
@pytest.mark.parametrize("order", [2, 4, 7, 10])
def test_place_observer_repeated_poles_observer_form(bandwidth, order):
    # A plant 1/(s^order + 3 s + 2) in observer canonical form; all poles at -bandwidth.
    den = np.zeros(order + 1)
    den[0], den[-2], den[-1] = 1.0, 3.0, 2.0
    S = dobkit.tf([1.0], den).to_ss("observer")
    L = dobkit.place_observer(S.A, S.C, poles=[-bandwidth] * order)
    assert L.shape == (order, 1)
    # exact check with sympy: det(sI - A + L C) vs (s + bandwidth)^order, coefficient-wise
    M = sp.Matrix((S.A - L @ S.C).tolist()).applyfunc(lambda v: sp.Rational(float(v)))
    got = sp.Poly((s * sp.eye(order) - M).det(), s).all_coeffs()
    want = sp.Poly((s + sp.Rational(bandwidth)) ** order, s).all_coeffs()
    for k, (g, w) in enumerate(zip(got, want, strict=True)):
        assert abs(float(g - w)) <= 1e-12 * float(abs(w)), (k, float(g), float(w))


def test_place_observer_general_pair_and_errors():
    A = np.array([[0.0, 1.0, 0.0], [-2.0, -0.3, 1.0], [0.5, 0.0, -1.0]])
    C = np.array([[1.0, 0.0, 0.0]])
    L = dobkit.place_observer(A, C, char_poly=[1.0, 30.0, 300.0, 1000.0])
    got = np.poly(A - L @ C)
    np.testing.assert_allclose(got, [1.0, 30.0, 300.0, 1000.0], rtol=1e-10)
    with pytest.raises(dobkit.ObservabilityError):
        dobkit.place_observer(np.diag([-1.0, -2.0]), [[1.0, 0.0]], poles=[-5.0, -5.0])
    with pytest.raises(dobkit.DimensionError, match="expected 3 poles"):
        dobkit.place_observer(A, C, poles=[-1.0, -2.0])
    with pytest.raises(dobkit.InvalidValueError, match="conjugate"):
        dobkit.place_observer(A, C, poles=[-1.0, -1 + 1j, -2 + 1j])
    with pytest.raises(TypeError, match="exactly one"):
        dobkit.place_observer(A, C)


def test_zoh_of_double_integrator_closed_form():
    m, T = 2.0, 1e-3
    G = dobkit.tf([1.0], [m, 0.0, 0.0])
    Gd = dobkit.c2d(G, T, "zoh")
    # ZOH of 1/(m s^2): T^2 (z + 1) / (2 m (z - 1)^2)
    want = dobkit.tf([T**2 / (2 * m), T**2 / (2 * m)], [1.0, -2.0, 1.0], dt=T)
    assert Gd.dt == T
    assert Gd.coefficient_error(want) <= 1e-12


@pytest.mark.parametrize("seed", range(6))
def test_c2d_matches_scipy_on_well_scaled_systems(seed):
    rng = np.random.default_rng(seed)
    den, _ = stable_poly(rng, int(rng.integers(1, 6)))
    num = rng.uniform(-2, 2, den.size - 1)
    S = dobkit.tf(num, den).to_ss()
    T = 0.05
    for method, sp_method in (("zoh", "zoh"), ("tustin", "bilinear")):
        Sd = dobkit.c2d(S, T, method)
        Ad, Bd, Cd, Dd, _ = sig.cont2discrete((S.A, S.B, S.C, S.D), T, method=sp_method)
        w = np.linspace(0.1, np.pi / T * 0.9, 50)
        z = np.exp(1j * w * T)
        ref = np.array(
            [(Cd @ np.linalg.solve(zi * np.eye(S.nstates) - Ad, Bd) + Dd)[0, 0] for zi in z]
        )
        np.testing.assert_allclose(Sd.frequency_response(w), ref, rtol=1e-11)


def test_tustin_prewarp_matches_at_the_warp_frequency():
    G = dobkit.tf([1.0], [1e-2, 0.3, 1.0])
    T, wp = 1e-2, 40.0
    Gd = dobkit.c2d(G.to_ss(), T, "tustin", prewarp=wp)
    assert abs(Gd.frequency_response([wp])[0] - G.frequency_response([wp])[0]) <= 1e-12 * abs(
        G.frequency_response([wp])[0]
    )
    plain = dobkit.c2d(G.to_ss(), T, "tustin")
    assert abs(plain.frequency_response([wp])[0] - G.frequency_response([wp])[0]) > 1e-3


@pytest.mark.parametrize("order", [1, 4, 7, 10])
@pytest.mark.parametrize("tau", [1e-5, 1e-3, 1.0, 1e2])
def test_discretised_q_keeps_unit_dc_gain(order, tau):
    num, den = eq18(binomial_den(tau, order), 1)
    Q = dobkit.tf(num, den)
    for ratio in (0.05, 0.5):
        Qd = dobkit.c2d(Q.to_ss(), ratio * tau, "zoh")
        assert abs(Qd.dcgain() - 1.0) <= 1e-12, Qd.dcgain()


def test_peak_gain_of_state_space_and_control_objects():
    G = dobkit.tf([1.0], [1.0, 2e-3, 1.0])
    S = G.to_ss().similarity(np.array([[2.0, 0.3], [0.1, 1.0]]))
    assert dobkit.peak_gain(S)[0] == pytest.approx(dobkit.peak_gain(G)[0], rel=1e-9)
    assert dobkit.peak_gain(S.to_control())[0] == pytest.approx(dobkit.peak_gain(G)[0], rel=1e-9)


def test_interop_round_trips():
    S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], 0.0)
    C = S.to_control()
    assert isinstance(C, ct.StateSpace)
    back = dobkit.ss(C)
    np.testing.assert_array_equal(back.A, S.A)
    assert dobkit.as_tf(C).allclose(S.to_tf(), rtol=1e-15)
    assert dobkit.ss(dobkit.tf([1.0], [1.0, 1.0])).nstates == 1
    import pickle

    P = pickle.loads(pickle.dumps(S))
    np.testing.assert_array_equal(P.B, S.B)


@pytest.mark.parametrize(
    ("args", "exc", "match"),
    [
        (([[1.0, 2.0]], [[1.0]], [[1.0]], [[0.0]]), dobkit.DimensionError, "square"),
        (([[1.0]], [[1.0], [2.0]], [[1.0]], [[0.0]]), dobkit.DimensionError, "B must have 1 rows"),
        (([[1.0]], [[1.0]], [[1.0, 2.0]], [[0.0]]), dobkit.DimensionError, "C must have 1 col"),
        (([[1.0]], [[1.0]], [[1.0]], [[0.0, 1.0]]), dobkit.DimensionError, "D must be 1x1"),
        (([[np.nan]], [[1.0]], [[1.0]], [[0.0]]), dobkit.InvalidValueError, r"A must be finite"),
        (([[1j]], [[1.0]], [[1.0]], [[0.0]]), dobkit.InvalidValueError, "complex"),
        ((np.ones((2, 2, 2)), [[1.0]], [[1.0]], [[0.0]]), dobkit.DimensionError, "2-D"),
    ],
)
def test_state_space_bad_input(args, exc, match):
    with pytest.raises(exc, match=match):
        dobkit.ss(*args)


def test_c2d_and_to_ss_bad_input():
    G = dobkit.tf([1.0], [1.0, 1.0])
    for Ts in (0.0, -1.0, np.nan):
        with pytest.raises(dobkit.InvalidValueError, match="Ts must be finite and > 0"):
            dobkit.c2d(G, Ts)
    with pytest.raises(dobkit.InvalidValueError, match="method must be"):
        dobkit.c2d(G, 0.1, method="foh")
    with pytest.raises(dobkit.InvalidValueError, match="prewarp"):
        dobkit.c2d(G, 0.1, method="zoh", prewarp=1.0)
    with pytest.raises(dobkit.ImproperError):
        dobkit.tf([1.0, 0.0, 0.0], [1.0, 1.0]).to_ss()
    with pytest.raises(dobkit.InvalidValueError, match="form must be"):
        G.to_ss("modal")
    with pytest.raises(dobkit.TimebaseError):
        dobkit.c2d(dobkit.c2d(G, 0.1), 0.1)


@pytest.mark.parametrize("w", [1e2, 1e3, 1e4])
def test_uido_dhat_over_y_keeps_order_and_has_no_rhp_zero(w):
    # docs/numerics.md regression: the UIDO of 1/(m s^2) with a constant-disturbance generator
    # (eqs. 36-43, k = 1), all observer poles at -w. H_yd = K (sI - A + L C)^-1 L (eq. 44) is
    # l_3 s^2 / (s + w)^3 by eq. (56) (det(sI - A) = s^2, Xi = l_3). slycot's ss2tf loses the
    # double zero at 0 and reports a right-half-plane zero at w = 1e4.
    m = 2.0
    A = np.array([[0.0, 0.0, 1 / m], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    C = np.array([[0.0, 1.0, 0.0]])
    K = np.array([[0.0, 0.0, 1.0]])
    L = dobkit.place_observer(A, C, poles=[-w] * 3)
    H = dobkit.ss(A - L @ C, L, K, 0.0).to_tf()
    assert H.den.size - 1 == 3
    closed = dobkit.tf([L[2, 0], 0.0, 0.0], np.poly([-w] * 3))
    assert H.coefficient_error(closed) <= 1e-12
    z = H.zeros()
    assert np.all(np.abs(z) <= 1e-6 * w)  # the double zero at s = 0, to rounding
    assert np.all(z.real <= 1e-9 * w)  # and no right-half-plane zero


@pytest.mark.parametrize("seed", range(12))
def test_zeros_two_independent_ways(seed):
    # roots of the ss -> tf numerator vs the zero-dynamics eigenvalues, on well-conditioned
    # modal realisations; both against the zeros the system was built from.
    rng = np.random.default_rng(200 + seed)
    n = int(rng.integers(2, 7))
    nz = int(rng.integers(0, n))
    scale = 10.0 ** rng.uniform(-3, 4)
    poles = -rng.uniform(0.5, 5.0, n) * scale
    zeros = rng.uniform(0.5, 5.0, nz) * rng.choice([-1.0, 1.0], nz) * scale
    num = np.poly(zeros) if nz else np.array([1.0])
    den = np.poly(poles)
    residues = np.polyval(num, poles) / np.polyval(np.polyder(den), poles)
    T = np.eye(n) * 2 + 0.3 * np.sin(np.add.outer(np.arange(n), 2 * np.arange(n)))
    S = dobkit.ss(np.diag(poles), np.ones((n, 1)), residues[None, :], 0.0).similarity(T)
    # Zeros are ill-conditioned functions of the realisation (seed 8: five zeros from -69 to
    # 273, relative condition ~1e11, and the residues carry rounding of their own), so the
    # intended zeros are matched to 1e-3 and the two methods to each other to 1e-4.
    a, b = S.zeros(), S.invariant_zeros()
    assert a.size == nz and b.size == nz
    np.testing.assert_allclose(np.sort(a.real), np.sort(zeros), rtol=1e-3, atol=1e-9 * scale)
    np.testing.assert_allclose(np.sort(b.real), np.sort(a.real), rtol=1e-4, atol=1e-9 * scale)
    np.testing.assert_allclose(a.imag, 0.0, atol=1e-3 * scale)


@pytest.mark.parametrize("w", [1e-2, 1.0, 1e2, 1e3, 1e4, 1e5])
@pytest.mark.parametrize("n", range(1, 11))
def test_place_observer_integrator_chain_closed_form(n, w):
    # x_k' = x_{k+1}, y = x_1 (A nilpotent, not in observer form): det(sI - A + L C) =
    # s^n + l_1 s^(n-1) + ... + l_n, so all poles at -w need l_k = C(n, k) w^k exactly.
    A = np.eye(n, k=1)
    C = np.zeros((1, n))
    C[0, 0] = 1.0
    L = dobkit.place_observer(A, C, poles=[-w] * n).ravel()
    want = np.array([math.comb(n, k) * w**k for k in range(1, n + 1)])
    np.testing.assert_allclose(L, want, rtol=1e-11)


@pytest.mark.parametrize("w", [1e-2, 1.0, 1e2, 1e3, 1e4, 1e5])
def test_place_observer_uido_double_integrator_cubic_generator(w):
    # The UIDO of 1/(m s^2) with a 1/s^3 generator (5 states, all poles at -w): the gains have
    # the closed form [10 w^2, 5 w, m w^5, 5 m w^4, 10 m w^3] (the case; the Schur
    # iteration used to fail on this nilpotent A for every w from 1e2 to 1e4).
    m = 2.0
    U = dobkit.Uido(dobkit.tf([1.0], [m, 0.0, 0.0]), integrators=3, cutoff=w)
    L = dobkit.place_observer(U.A, U.C, poles=[-w] * 5).ravel()
    want = [10 * w**2, 5 * w, m * w**5, 5 * m * w**4, 10 * m * w**3]
    np.testing.assert_allclose(L, want, rtol=1e-11)
    # and det(sI - A + L C) = (s + w)^5 exactly in sympy, coefficient-wise
    M = sp.Matrix((U.A - np.outer(L, U.C)).tolist()).applyfunc(lambda v: sp.Rational(float(v)))
    got = sp.Poly((s * sp.eye(5) - M).det(), s).all_coeffs()
    ref = sp.Poly((s + sp.Rational(w)) ** 5, s).all_coeffs()
    for k, (g, r) in enumerate(zip(got, ref, strict=True)):
        assert abs(float(g - r)) <= 1e-11 * float(abs(r)), (k, float(g), float(r))


def test_matrices_come_back_c_contiguous():
    """Numpy's default layout for every matrix the core returns."""
    S = dobkit.ss([[0.0, 1.0], [-2.0, -3.0]], [[0.0], [1.0]], [[1.0, 0.0]], [[0.0]])
    U = dobkit.Uido(dobkit.tf([1.0], [1.0, 0.0, 0.0]), integrators=1, cutoff=10.0)
    arm = dobkit.robots.TwoLinkArm((1.0, 0.8), (0.5, 0.4), (0.25, 0.2), (0.02, 0.01))
    for m in (S.A, S.B, S.C, S.obsv(), U.A, U.L, arm.mass_matrix([0.1, 0.2])):
        assert m.flags.c_contiguous and m.dtype == np.float64
    assert np.array_equal(S.A, [[0.0, 1.0], [-2.0, -3.0]])
