"""Hypothesis properties: field axioms at random points, pickling and python-control round trips."""

import copy
import pickle

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

import dobkit

coef = st.floats(min_value=-10, max_value=10, allow_nan=False).filter(lambda v: abs(v) > 1e-3)


@st.composite
def systems(draw):
    num = draw(st.lists(coef, min_size=1, max_size=4))
    den = draw(st.lists(coef, min_size=1, max_size=4))
    return dobkit.tf(num, den)


points = st.complex_numbers(min_magnitude=0.1, max_magnitude=10.0, allow_nan=False)


def close(a: complex, b: complex, scale: float) -> bool:
    return abs(a - b) <= 1e-9 * max(scale, 1.0)


@given(systems(), systems(), systems(), points)
def test_field_axioms_at_a_point(a, b, c, s):
    va, vb, vc = a(s), b(s), c(s)
    assume(all(np.isfinite(v) and abs(v) < 1e6 for v in (va, vb, vc)))
    scale = max(abs(va), abs(vb), abs(vc)) ** 3
    assert close((a + b)(s), va + vb, scale)
    assert close((a + b)(s), (b + a)(s), scale)
    assert close((a * b)(s), va * vb, scale)
    assert close((a * (b + c))(s), (a * b + a * c)(s), scale)
    assert close(((a + b) + c)(s), (a + (b + c))(s), scale)
    assert close((a - a)(s), 0.0, scale)
    assert close((-a)(s), -va, scale)
    if abs(vb) > 1e-3:
        assert close((a / b)(s), va / vb, scale / abs(vb))
        assert close((b * b**-1)(s), 1.0, scale)


@given(systems(), st.one_of(st.none(), st.floats(min_value=1e-4, max_value=10.0)))
def test_pickle_and_copy_round_trip(g, dt):
    h = dobkit.tf(g.num, g.den, dt=dt)
    for back in (pickle.loads(pickle.dumps(h)), copy.deepcopy(h), copy.copy(h)):
        assert back.dt == h.dt
        np.testing.assert_array_equal(back.num, h.num)
        np.testing.assert_array_equal(back.den, h.den)
        assert repr(back) == repr(h)


@given(systems())
def test_repr_round_trip(g):
    back = eval(repr(g), {"TransferFunction": dobkit.TransferFunction})
    np.testing.assert_array_equal(back.num, g.num)
    np.testing.assert_array_equal(back.den, g.den)


@given(systems(), st.one_of(st.none(), st.floats(min_value=1e-4, max_value=10.0)))
def test_to_control_round_trip(g, dt):
    h = dobkit.tf(g.num, g.den, dt=dt)
    back = dobkit.tf(h.to_control())
    assert back.dt == h.dt
    np.testing.assert_array_equal(back.num, h.num)
    np.testing.assert_array_equal(back.den, h.den)


@given(systems())
def test_minreal_preserves_the_function(g):
    m = g.minreal()
    for s in (0.3 + 1.1j, -2.0 + 0.5j, 4.0j):
        v, w = g(s), m(s)
        if np.isfinite(v) and abs(v) < 1e8:
            assert abs(v - w) <= 1e-7 * max(abs(v), 1.0)
