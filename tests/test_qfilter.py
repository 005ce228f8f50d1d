"""design_q (eqs. 18, 21, 22) against closed forms, sympy and the structural requirements."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
import sympy as sp

import dobkit

TAUS = [1e-5, 1e-3, 1e-1, 1.0, 1e2]


@pytest.mark.parametrize("tau", TAUS)
def test_eq24_and_eq29(tau):
    m = 2.0
    Q24 = dobkit.design_q(([1.0], [m, 0.0]), cutoff=1 / tau)
    assert Q24.order == 1 and Q24.relative_degree == 1 and Q24.integrators == 1 and Q24.n_u == 0
    assert Q24.coefficient_error(dobkit.tf([1.0], [tau, 1.0])) <= 1e-15
    Q29 = dobkit.design_q(
        ([1.0], [m, 0.0, 0.0]), cutoff=1 / tau, integrators=2, prototype="butterworth"
    )
    want = dobkit.tf([2 * tau, 1.0], [tau**3, 2 * tau**2, 2 * tau, 1.0])
    assert Q29.order == 3 and Q29.coefficient_error(want) <= 1e-15
    np.testing.assert_allclose(Q29.f, [2 * tau, 2 * tau**2, tau**3], rtol=1e-15)


def test_eq21_closed_form_with_sympy():
    # P_n = (1 - s)/(s + 1)^2: rho_p = 1, N_u = 1 - s, n_i = 2 -> n_q = 3 (eq. 22).
    # Eq. (21): numerator 1 + f_1 s + g_1 s^2 divisible by (1 - s) -> g_1 = -(1 + f_1).
    s, w = sp.symbols("s w", positive=True)
    F = sp.expand((s / w + 1) ** 3)
    f1 = F.coeff(s, 1)
    g1 = sp.solve(sp.Eq((1 + f1 * s + sp.Symbol("g") * s**2).subs(s, 1), 0), sp.Symbol("g"))[0]
    assert sp.simplify(g1 + 1 + f1) == 0
    for wv in (0.5, 3.0, 40.0):
        Q = dobkit.design_q(([-1.0, 1.0], [1.0, 2.0, 1.0]), cutoff=wv, integrators=2)
        assert Q.order == 3 and Q.n_u == 1
        want_num = [float(g1.subs(w, wv)), float(f1.subs(w, wv)), 1.0]
        want_den = [float(F.coeff(s, k).subs(w, wv)) for k in (3, 2, 1, 0)]
        assert Q.coefficient_error(dobkit.tf(want_num, want_den)) <= 1e-14
        np.testing.assert_allclose(Q.g, [float(g1.subs(w, wv))], rtol=1e-14)


def random_nmp_plant(rng):
    n_p = int(rng.integers(2, 6))
    poles = -rng.uniform(0.3, 5.0, n_p)
    n_n = int(rng.integers(1, n_p))
    n_unstable = int(rng.integers(1, n_n + 1))
    zeros = list(rng.uniform(0.2, 4.0, n_unstable)) + list(-rng.uniform(0.2, 4.0, n_n - n_unstable))
    gain = rng.uniform(0.5, 3.0)
    return gain * np.poly(zeros), np.poly(poles), np.array(zeros), n_unstable


@pytest.mark.parametrize("seed", range(25))
def test_non_minimum_phase_requirements(seed):
    rng = np.random.default_rng(seed)
    num, den, zeros, n_unstable = random_nmp_plant(rng)
    P = dobkit.tf(num, den)
    rho_p = den.size - num.size
    n_i = int(rng.integers(1, 4))
    rho_q = rho_p + int(rng.integers(0, 2))
    cutoff = 10 ** rng.uniform(-0.5, 1.5)
    proto = "binomial" if seed % 2 else "butterworth"
    Q = dobkit.design_q(P, cutoff=cutoff, integrators=n_i, relative_degree=rho_q, prototype=proto)
    assert Q.n_u == n_unstable
    assert Q.order == n_i + rho_q + n_unstable - 1  # eq. (22)
    assert Q.relative_degree == rho_q
    # N_u divides the numerator: Q vanishes at each unstable plant zero
    for z in zeros[zeros > 0]:
        scale = np.polyval(np.abs(Q.num), abs(z))  # sum |c_k| |z|^k: the rounding scale
        assert abs(np.polyval(Q.num, z)) <= 1e-12 * scale
    # 1 - Q has exactly n_i zeros at s = 0 (exact zeros, eq. 19); Q(0) = 1
    S = Q.one_minus_q()
    assert np.all(S.num[-n_i:] == 0.0) and S.num[-n_i - 1] != 0.0
    assert Q.dcgain() == 1.0 and S.dcgain() == 0.0
    # Q P_n^-1 proper, stable, and equal to Q / P_n
    K = Q.QPn_inv(P)
    assert K.is_proper() and K.is_stable()
    for sv in (0.3j, 1.7 + 2j, 25j):
        assert abs(K(sv) - Q(sv) / P(sv)) <= 1e-9 * abs(K(sv))
    assert Q.is_stable()


def test_explicit_poles_and_pickling():
    P = dobkit.tf([1.0], [1.0, 0.0, 0.0])
    poles = [-3.0, -2.0 + 1.0j, -2.0 - 1.0j]
    Q = dobkit.design_q(P, integrators=2, prototype=poles)
    np.testing.assert_allclose(np.sort_complex(Q.poles()), np.sort_complex(poles), rtol=1e-12)
    assert Q.prototype == "poles" and Q.cutoff is None
    R = pickle.loads(pickle.dumps(Q))
    assert isinstance(R, dobkit.QFilter) and R.allclose(Q, rtol=0)
    assert isinstance(Q * 2, dobkit.TransferFunction)


@pytest.mark.parametrize(
    ("kwargs", "plant", "exc", "match"),
    [
        (
            {"cutoff": 1.0, "relative_degree": 1},
            ([1.0], [1.0, 0.0, 0.0]),
            dobkit.InvalidValueError,
            "rho_q = 1 < rho_p = 2",
        ),
        ({"cutoff": 0.0}, ([1.0], [1.0, 0.0]), dobkit.InvalidValueError, "cutoff must be"),
        ({"cutoff": float("nan")}, ([1.0], [1.0, 0.0]), dobkit.InvalidValueError, "cutoff"),
        (
            {"cutoff": 1.0, "integrators": -1},
            ([1.0], [1.0, 0.0]),
            dobkit.InvalidValueError,
            "integrators",
        ),
        (
            {"cutoff": 1.0, "integrators": 0},
            ([1.0], [1.0, 0.0]),
            dobkit.InvalidValueError,
            "integrators",
        ),
        (
            {"cutoff": 1.0, "unstable_zeros": []},
            ([-1.0, 1.0], [1.0, 2.0, 1.0]),
            dobkit.UnstableError,
            "N_s must be stable",
        ),
        ({"cutoff": 1.0}, ([1.0, 0.0], [1.0, 2.0, 1.0]), dobkit.ObservabilityError, "3.4.4"),
        ({"cutoff": 1.0}, ([1.0, 0.0, 0.0], [1.0, 1.0]), dobkit.ImproperError, "proper"),
        ({"prototype": [-1.0]}, ([1.0], [1.0, 0.0, 0.0]), dobkit.DimensionError, "n_q = n_i"),
        (
            {"integrators": 2, "prototype": [-1.0, 1.0, -2.0]},
            ([1.0], [1.0, 0.0, 0.0]),
            dobkit.UnstableError,
            "left half plane",
        ),
        (
            {"integrators": 2, "prototype": [-1.0, -1 + 1j, -2 + 1j]},
            ([1.0], [1.0, 0.0, 0.0]),
            dobkit.InvalidValueError,
            "conjugate",
        ),
        (
            {"prototype": "chebyshev", "cutoff": 1.0},
            ([1.0], [1.0, 0.0]),
            dobkit.InvalidValueError,
            "prototype must be",
        ),
        (
            {"cutoff": 1.0, "unstable_zeros": [5.0]},
            ([-1.0, 1.0], [1.0, 2.0, 1.0]),
            dobkit.InvalidValueError,
            "not zeros of the plant",
        ),
    ],
)
def test_bad_designs(kwargs, plant, exc, match):
    with pytest.raises(exc, match=match):
        dobkit.design_q(plant, **kwargs)


def test_explicit_denominator_prototype():
    # A denominator given as a transfer function (any scaling): Q of eq. (29) from s^3 + 2s^2 +
    # 2s + 1 at tau = 1e-3, i.e. F(s) = B_3(tau s).
    tau = 1e-3
    proto = dobkit.tf([1.0], [tau**3, 2 * tau**2, 2 * tau, 1.0]) * 7.0
    Q = dobkit.design_q(([1.0], [2.0, 0.0, 0.0]), integrators=2, prototype=proto)
    want = dobkit.tf([2 * tau, 1.0], [tau**3, 2 * tau**2, 2 * tau, 1.0])
    assert Q.coefficient_error(want) <= 1e-15 and Q.prototype == "denominator"
    with pytest.raises(dobkit.DimensionError, match="degree n_q"):
        dobkit.design_q(([1.0], [2.0, 0.0, 0.0]), integrators=2, prototype=dobkit.tf([1], [1, 1]))
    with pytest.raises(dobkit.UnstableError, match="left half plane"):
        dobkit.design_q(
            ([1.0], [2.0, 0.0, 0.0]),
            integrators=2,
            prototype=dobkit.tf([1.0], [1.0, -1.0, 2.0, 1.0]),
        )


def test_rounding_level_leading_coefficient_is_refused_naming_it():
    # 1/(2 s^2) after a state-space round trip with slycot: (5.6e-17 s + 0.5)/s^2
    P = dobkit.tf([5.6e-17, 0.5], [1.0, 0.0, 0.0])
    with pytest.raises(dobkit.InvalidValueError, match=r"5\.6e-17.*tol="):
        dobkit.design_q(P, cutoff=1e3, integrators=2)
    with pytest.raises(dobkit.InvalidValueError, match=r"5\.6e-17"):
        dobkit.Uido(P, cutoff=1e3)
    stripped = dobkit.tf(P, tol=1e-12)
    assert list(stripped.num) == [0.5] and stripped.relative_degree == 2
    q = dobkit.design_q(stripped, cutoff=1e3, integrators=2)
    assert q.relative_degree == 2
    # a genuine small coefficient is not rounding: a zero at 1e5 rad/s stays
    g = dobkit.tf([1e-5, 1.0], [1.0, 0.0, 0.0])
    assert dobkit.tf(g, tol=1e-12).num.size == 2
    assert dobkit.design_q(g, cutoff=10.0).relative_degree == 1
    with pytest.raises(dobkit.InvalidValueError, match="tol"):
        dobkit.tf(P, tol=0.5)
