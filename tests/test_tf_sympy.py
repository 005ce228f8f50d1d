"""Transfer-function algebra against sympy, exactly, on small-integer polynomials."""

import sympy as sp
from hypothesis import assume, given
from hypothesis import strategies as st

import dobkit

from helpers import s_sym, sympy_poly, to_sympy

ints = st.integers(min_value=-9, max_value=9)
nonzero = st.integers(min_value=1, max_value=9)


@st.composite
def int_tf(draw):
    num = draw(st.lists(ints, min_size=1, max_size=4))
    den = [draw(nonzero), *draw(st.lists(ints, min_size=0, max_size=3))]
    return num, den


def same(a: sp.Expr, b: sp.Expr) -> bool:
    na, da = sp.fraction(sp.together(a))
    nb, db = sp.fraction(sp.together(b))
    return sp.expand(na * db - nb * da) == 0


@given(int_tf(), int_tf())
def test_add_sub_mul_div_match_sympy(a, b):
    A = dobkit.tf(*a)
    B = dobkit.tf(*b)
    sa = sympy_poly(a[0]) / sympy_poly(a[1])
    sb = sympy_poly(b[0]) / sympy_poly(b[1])
    assert same(to_sympy(A + B), sa + sb)
    assert same(to_sympy(A - B), sa - sb)
    assert same(to_sympy(A * B), sa * sb)
    if any(b[0]):
        assert same(to_sympy(A / B), sa / sb)


@given(int_tf(), int_tf(), st.sampled_from([-1.0, 1.0]))
def test_feedback_matches_sympy(a, b, sign):
    A = dobkit.tf(*a)
    B = dobkit.tf(*b)
    sa = sympy_poly(a[0]) / sympy_poly(a[1])
    sb = sympy_poly(b[0]) / sympy_poly(b[1])
    expected = sa / (1 - sp.Integer(int(sign)) * sa * sb)
    # an algebraic loop is the error tests' case
    assume(not same(1 - sp.Integer(int(sign)) * sa * sb, sp.Integer(0)))
    assert same(to_sympy(A.feedback(B, sign=sign)), expected)


@given(int_tf(), st.integers(min_value=-3, max_value=3))
def test_integer_powers_match_sympy(a, k):
    A = dobkit.tf(*a)
    sa = sympy_poly(a[0]) / sympy_poly(a[1])
    assume(k >= 0 or any(a[0]))  # 1/0: the error tests
    assert same(to_sympy(A**k), sa**k)


@given(
    st.lists(nonzero, min_size=1, max_size=3),
    st.lists(nonzero, min_size=1, max_size=3),
    st.lists(nonzero, min_size=1, max_size=3),
    st.integers(0, 3),
)
def test_minreal_cancels_the_common_factor_exactly(f, n, d, k):
    # N F s^k / (D F s^k): minreal must return N/D (up to normalisation) when N, D coprime.
    N, D, F = sympy_poly(n), sympy_poly(d), sympy_poly(f)
    assume(sp.degree(sp.gcd(N, D), s_sym) == 0 and sp.degree(F, s_sym) > 0)
    num = sp.Poly(sp.expand(N * F * s_sym**k), s_sym).all_coeffs()
    den = sp.Poly(sp.expand(D * F * s_sym**k), s_sym).all_coeffs()
    G = dobkit.tf([float(c) for c in num], [float(c) for c in den]).minreal()
    assert G.den.size - 1 == sp.degree(D, s_sym)
    assert G.num.size - 1 == sp.degree(N, s_sym)
    # Coefficients to rounding: compare with the exact N/D after the same normalisation.
    want = dobkit.tf(
        [float(c) for c in sp.Poly(N, s_sym).all_coeffs()],
        [float(c) for c in sp.Poly(D, s_sym).all_coeffs()],
    )
    assert G.coefficient_error(want) <= 1e-10


def test_dcgain_is_the_limit():
    # Limits from sympy, including common factors of s that python-control turns into nan.
    cases = [([1, 0], [1, 0]), ([3, 0, 0], [1, 2, 0]), ([2, 5, 0], [7, 0]), ([1, 2], [3, 4])]
    for num, den in cases:
        want = sp.limit(sympy_poly(num) / sympy_poly(den), s_sym, 0)
        got = dobkit.tf(num, den).dcgain()
        assert got == float(want)
    assert dobkit.tf([1], [1, 0]).dcgain() == float("inf")
    assert dobkit.tf([-1], [1, 0]).dcgain() == float("-inf")
