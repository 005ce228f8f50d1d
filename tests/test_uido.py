"""UIDO (section 3): eqs. 41-59 against sympy and the state space, equivalence with a DEF."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import dobkit

s = sp.Symbol("s")


def sym_matrix(M):
    return sp.Matrix(np.atleast_2d(M).tolist()).applyfunc(lambda v: sp.Rational(float(v)))


def to_float_tf(expr) -> dobkit.TransferFunction:
    num, den = sp.fraction(sp.cancel(sp.together(expr)))
    pn, pd = sp.Poly(num, s), sp.Poly(den, s)
    lc = pd.LC()
    return dobkit.tf(
        [float(c / lc) for c in pn.all_coeffs()], [float(c / lc) for c in pd.all_coeffs()]
    )


@pytest.mark.parametrize("k", [1, 2, 3])
@pytest.mark.parametrize("w", [1.0, 1e2, 1e4])
@pytest.mark.parametrize("m", [0.5, 3.0])
def test_double_integrator_closed_form_gain(k, w, m):
    # det(sI - A_uido + L C_uido) = (s^2 + l2 s + l1) s^k + (1/m) Xi(s) = (s + w)^(2 + k):
    # derived here with sympy, compared coefficient by coefficient.
    U = dobkit.Uido(dobkit.tf([1.0], [m, 0.0, 0.0]), integrators=k, cutoff=w)
    ls = sp.symbols(f"l1:{3 + k}")
    lhs = (s**2 + ls[1] * s + ls[0]) * s**k + sum(ls[2 + j] * s**j for j in range(k)) / m
    eqs = sp.Poly(sp.expand(lhs - (s + w) ** (2 + k)), s).all_coeffs()
    sol = sp.solve(eqs, ls, dict=True)[0]
    want = np.array([float(sol[v]) for v in ls])
    np.testing.assert_allclose(U.L.ravel(), want, rtol=1e-12)


@pytest.mark.parametrize(
    ("num", "den", "k", "w", "tol"),
    [
        ([1.0], [2.0, 0.0, 0.0], 8, 1e5, 1e-12),  # n_p + k = 10 at 1e5 rad/s
        ([1.0], [2.0, 0.0, 0.0], 3, 1e4, 1e-12),
        ([1.0, 2.0], [1.0, 3.0, 3.0, 1.0], 2, 1.0, 1e-12),
        ([1.0, 2.0], [1.0, 3.0, 3.0, 1.0], 2, 1e3, 1e-12),
        # the zero at -2 sits next to the generator's double eigenvalue at 0 on the scale of
        # the bandwidth: the Bezout system's conditioning ~ (w/2)^2 costs ~9 digits here
        ([1.0, 2.0], [1.0, 3.0, 3.0, 1.0], 2, 1e5, 1e-6),
    ],
)
def test_gain_places_the_poles_exactly_sympy(num, den, k, w, tol):
    U = dobkit.Uido(dobkit.tf(num, den), integrators=k, cutoff=w)
    n = U.A.shape[0]
    A, L, C = sym_matrix(U.A), sym_matrix(U.L), sym_matrix(U.C)
    got = sp.Poly((s * sp.eye(n) - A + L * C).det(method="berkowitz"), s).all_coeffs()
    want = sp.Poly((s + sp.Rational(w)) ** n, s).all_coeffs()
    for g, v in zip(got, want, strict=True):
        assert abs(float(g - v)) <= tol * float(abs(v))


def test_closed_forms_54_to_59_against_the_state_space():
    P = dobkit.tf([-0.5, 1.0], [1.0, 2.0, 3.0])  # non-minimum-phase zero at s = 2
    U = dobkit.Uido(P, integrators=2, cutoff=4.0)
    A, B, C, K, L = (sym_matrix(M) for M in (U.A, U.B, U.C, U.K, U.L))
    Minv = (s * sp.eye(A.shape[0]) - A + L * C).inv()
    Hyd = to_float_tf((K * Minv * L)[0, 0])  # eq. (44)
    Hud = to_float_tf((K * Minv * B)[0, 0])  # eq. (45)
    assert U.H_yd.coefficient_error(Hyd) <= 1e-12  # eq. (56)
    assert U.H_ud.coefficient_error(Hud) <= 1e-12  # eq. (57)
    assert (-U.H_ud).coefficient_error(U.Q) == 0.0  # eq. (59)
    # eq. (58): H_yd = Q P_n^-1
    for sv in (0.3j, 1.1 + 2j):
        assert abs(U.H_yd(sv) - U.Q(sv) / P(sv)) <= 1e-10 * abs(U.H_yd(sv))
    # relative degree rho_p + 1 (section 3.4.1)
    assert U.Q.relative_degree == 2
    # observer_ss realises the same transfer functions
    obs = U.observer_ss()
    assert obs.ninputs == 2 and obs.noutputs == 1 + 2
    ud = dobkit.ss(obs.A, obs.B[:, :1], obs.C[:1, :], 0.0)
    assert ud.to_tf().coefficient_error(U.H_ud) <= 1e-10


@pytest.mark.parametrize("k", [1, 2, 3])
def test_all_poles_at_one_place_is_the_binomial_q_of_eq18(k):
    # P_n = 1/(m s^2): Q_UIDO equals the binomial Q of eq. (18) with n_q = n_p + k,
    # rho_q = rho_p + 1 (sections 3.3, 3.4.1)
    w, m = 50.0, 2.0
    P = dobkit.tf([1.0], [m, 0.0, 0.0])
    U = dobkit.Uido(P, integrators=k, cutoff=w)
    Qb = dobkit.design_q(P, cutoff=w, integrators=k, relative_degree=3)
    assert Qb.order == 2 + k
    assert U.Q.coefficient_error(Qb) <= 1e-12


@pytest.mark.parametrize("w", [1.0, 1e2, 1e4])
def test_to_def_reproduces_q_uido(w):
    P = dobkit.tf([-1.0, 1.0], [1.0, 3.0, 2.0])  # NMP: N_u = N
    U = dobkit.Uido(P, integrators=2, cutoff=w)
    Q = U.to_def()
    assert isinstance(Q, dobkit.QFilter)
    assert Q.order == 2 + 2 and Q.n_u == 1 and Q.integrators == 2 and Q.relative_degree == 2
    assert Q.coefficient_error(U.Q) <= 1e-12


def test_sinusoidal_generator():
    w0 = 3.0
    P = dobkit.tf([1.0], [1.0, 0.0, 0.0])
    U = dobkit.Uido(P, generator=[1.0, 0.0, w0**2], cutoff=20.0)
    S = U.one_minus_q()
    assert abs(S(1j * w0)) <= 1e-12  # 1 - Q vanishes at the generator's frequency
    assert abs(1 - U.Q(1j * w0)) <= 1e-12
    Q = U.to_def()  # eq. (62): not an eq. (21) QFilter
    assert not isinstance(Q, dobkit.QFilter) and Q.coefficient_error(U.Q) == 0.0


def test_bad_input():
    P = dobkit.tf([1.0], [1.0, 0.0, 0.0])
    with pytest.raises(dobkit.ObservabilityError, match="coincide"):
        dobkit.Uido(dobkit.tf([1.0, 0.0], [1.0, 2.0, 1.0]), integrators=1, cutoff=5.0)
    with pytest.raises(dobkit.ImproperError):
        dobkit.Uido(dobkit.tf([1.0, 1.0], [1.0, 2.0]), cutoff=5.0)
    with pytest.raises(dobkit.InvalidValueError, match="monic"):
        dobkit.Uido(P, generator=[2.0, 0.0, 1.0], cutoff=5.0)
    with pytest.raises(dobkit.InvalidValueError, match="monic"):
        dobkit.Uido(P, generator=[1.0], cutoff=5.0)
    with pytest.raises(dobkit.UnstableError):
        dobkit.Uido(P, poles=[-1.0, -2.0, 3.0])
    with pytest.raises(dobkit.DimensionError, match="n_p \\+ k = 3"):
        dobkit.Uido(P, poles=[-1.0, -2.0])
    with pytest.raises(dobkit.InvalidValueError, match="conjugate"):
        dobkit.Uido(P, poles=[-1.0, -1 + 1j, -2 + 1j])
    for w in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(dobkit.InvalidValueError, match="bandwidth"):
            dobkit.Uido(P, cutoff=w)
    with pytest.raises(dobkit.InvalidValueError, match="k must be >= 1"):
        dobkit.Uido(P, integrators=0, cutoff=1.0)


def test_equivalent_uido_both_directions():
    P = dobkit.tf([-1.0, 1.0], [1.0, 3.0, 2.0])  # N = 1 - s, rho_p = 1
    q = dobkit.design_q(P, cutoff=5.0, integrators=2, relative_degree=2)  # N_u = N automatically
    U = dobkit.equivalent_uido(q, P)
    assert U.Q.coefficient_error(q) <= 1e-12
    back = dobkit.Uido(P, integrators=2, poles=q.design_poles).to_def()
    assert back.coefficient_error(q) <= 1e-12
    with pytest.raises(dobkit.InvalidValueError, match="rho_q = 1"):
        dobkit.equivalent_uido(dobkit.design_q(P, cutoff=5.0), P)
    Pz = dobkit.tf([1.0, 5.0], [1.0, 3.0, 2.0, 0.0])  # stable zero: a DEF leaves it out of N_u
    with pytest.raises(dobkit.InvalidValueError, match="N_u = N"):
        dobkit.equivalent_uido(dobkit.design_q(Pz, cutoff=5.0, relative_degree=3), Pz)


def test_from_def_pickles_and_to_def_is_a_qfilter_that_pickles():
    import pickle

    P = dobkit.tf([-1.0, 1.0], [1.0, 3.0, 2.0])
    q = dobkit.design_q(P, cutoff=5.0, integrators=2, relative_degree=2)
    U = dobkit.Uido.from_def(q, P)
    assert dobkit.equivalent_uido is dobkit.Uido.from_def
    U2 = pickle.loads(pickle.dumps(U))
    assert np.array_equal(U2.L, U.L)
    d = U.to_def()
    assert isinstance(d, dobkit.QFilter)
    d2 = pickle.loads(pickle.dumps(d))
    assert d2.coefficient_error(d) == 0.0 and d2.integrators == 2
    with pytest.raises(TypeError, match="QFilter"):
        dobkit.Uido.from_def(P, P)


def test_zeros_at_origin_counts_exact_factors():
    # (s^2 (s + 1)) / (s (s + 2)): one net zero at 0 (written out, not cancelled)
    G = dobkit.tf([1.0, 1.0, 0.0, 0.0], [1.0, 2.0, 0.0])
    assert G.zeros_at_origin == 1
    assert dobkit.tf([1.0], [1.0, 0.0, 0.0]).zeros_at_origin == -2
    q = dobkit.design_q(dobkit.tf([1.0], [1.0, 0.0, 0.0]), cutoff=10.0, integrators=3)
    assert q.one_minus_q().zeros_at_origin == 3


def _simulate_estimation_error(U, generator_state, w_sim, t_end, steps):
    """Plant + generator (true, eqs. 31-43) and the observer of observer_ss(), stepped
    exactly by ZOH (the combined system is autonomous: u = 0, d from the generator).
    """
    A, C, K = U.A, U.C, U.K
    obs = U.observer_ss()
    n = A.shape[0]
    big = np.block([[A, np.zeros((n, n))], [obs.B[:, 1:2] @ C, obs.A]])
    sysd = dobkit.c2d(
        dobkit.ss(big, np.zeros((2 * n, 1)), np.zeros((1, 2 * n)), 0.0), t_end / steps
    )
    Phi = sysd.A
    x = np.concatenate([np.zeros(n - generator_state.size), generator_state, np.zeros(n)])
    err = []
    for _ in range(steps):
        x = Phi @ x
        d = (K @ x[:n])[0]
        d_hat = obs.C[0] @ x[n:]
        err.append(abs(d - d_hat))
    return np.array(err)


@pytest.mark.parametrize(
    ("generator", "z0"),
    [
        (1, np.array([2.5])),  # constant disturbance 2.5
        (2, np.array([1.0, 0.7])),  # ramp (generator 1/s^2)
        ([1.0, 0.0, 9.0], np.array([0.0, 1.5])),  # sinusoid at w0 = 3
    ],
)
def test_observer_estimates_matching_disturbances(generator, z0):
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    kind = "integrators" if isinstance(generator, int) else "generator"
    U = dobkit.Uido(P, **{kind: generator}, cutoff=30.0)
    err = _simulate_estimation_error(U, z0, 30.0, t_end=3.0, steps=3000)
    assert err[:50].max() > 1e-3  # the estimate starts wrong (observer starts at zero) ...
    assert err[-100:].max() <= 1e-9 * max(1.0, err.max())  # ... and converges exactly


def test_mismatched_generator_leaves_an_error():
    # a constant-disturbance UIDO against a sinusoid: the error does not vanish
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    U_sin = dobkit.Uido(P, generator=[1.0, 0.0, 9.0], cutoff=30.0)
    U_const = dobkit.Uido(P, integrators=1, cutoff=30.0)
    # the true sinusoid through U_sin's augmented plant, estimated by U_const's observer
    n_true, n_obs = U_sin.A.shape[0], U_const.A.shape[0]
    obs = U_const.observer_ss()
    big = np.block([[U_sin.A, np.zeros((n_true, n_obs))], [obs.B[:, 1:2] @ U_sin.C, obs.A]])
    Phi = dobkit.c2d(
        dobkit.ss(big, np.zeros((n_true + n_obs, 1)), np.zeros((1, n_true + n_obs)), 0.0), 1e-3
    ).A
    x = np.concatenate([[0.0, 0.0, 0.0, 1.5], np.zeros(n_obs)])
    errs = []
    for _ in range(3000):
        x = Phi @ x
        errs.append(abs((U_sin.K @ x[:n_true])[0] - obs.C[0] @ x[n_true:]))
    assert np.max(errs[-500:]) > 1e-3


def test_zeros_of_h_yd_and_pickling():
    # H_yd = det(sI - A) Xi / Delta (eq. 56): its zeros are the plant's poles and Xi's roots
    P = dobkit.tf([1.0], [1.0, 3.0, 2.0])  # poles -1, -2
    U = dobkit.Uido(P, integrators=2, cutoff=10.0)
    z = np.sort_complex(U.H_yd.zeros())
    want = np.sort_complex(np.concatenate([[-2.0, -1.0], np.roots(U.Xi)]))
    np.testing.assert_allclose(z, want, rtol=1e-9)
    import pickle

    V = pickle.loads(pickle.dumps(U))
    np.testing.assert_array_equal(V.L, U.L)
    W = pickle.loads(pickle.dumps(dobkit.Uido(P, integrators=1, poles=[-3.0, -4.0, -5.0])))
    assert W.Q.coefficient_error(dobkit.Uido(P, integrators=1, poles=[-3.0, -4.0, -5.0]).Q) == 0


def test_equivalent_uido_of_a_binomial_uido_round_trips():
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    for k in (1, 2, 3):
        U = dobkit.Uido(P, integrators=k, cutoff=300.0)
        back = dobkit.equivalent_uido(U.to_def(), P)
        np.testing.assert_allclose(back.L, U.L, rtol=1e-9)
