"""Bad input gets a typed dobkit error naming the value (or TypeError), never a panic."""

import pickle

import control as ct
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import dobkit
from dobkit import (
    DimensionError,
    DivisionByZeroError,
    DobkitError,
    InvalidValueError,
    NumericalError,
    TimebaseError,
)

G = dobkit.tf([1.0], [1.0, 1.0])


def test_hierarchy():
    for exc in (
        InvalidValueError,
        DimensionError,
        NumericalError,
        DivisionByZeroError,
        TimebaseError,
        dobkit.ImproperError,
        dobkit.UnstableError,
        dobkit.ObservabilityError,
    ):
        assert issubclass(exc, DobkitError)
    assert issubclass(DobkitError, ValueError)
    assert dobkit.exceptions.DobkitError is DobkitError


@pytest.mark.parametrize(
    ("num", "den", "exc", "match"),
    [
        ([np.nan], [1.0], InvalidValueError, "numerator must be finite, got NaN at index 0"),
        ([1.0], [1.0, np.inf], InvalidValueError, "denominator must be finite, got inf at index 1"),
        ([], [1.0], InvalidValueError, "numerator must not be empty"),
        ([1.0], [], InvalidValueError, "denominator must not be empty"),
        ([1.0], [0.0, 0.0], InvalidValueError, "denominator: all coefficients are zero"),
        ([1.0 + 2j], [1.0], InvalidValueError, "complex coefficients"),
        ([1.0], np.array([1.0, 1j]), InvalidValueError, "complex coefficients"),
        ([[1.0, 2.0]], [1.0], DimensionError, r"1-D array, got shape \[1, 2\]"),
        ([1.0], np.ones((2, 2)), DimensionError, "1-D"),
        ("12", [1.0], TypeError, "numerator"),
        ([1.0], None, TypeError, "denominator"),
        ([1.0], [True, False], TypeError, "bool"),
    ],
)
def test_constructor_rejects(num, den, exc, match):
    with pytest.raises(exc, match=match):
        dobkit.TransferFunction(num, den)
    with pytest.raises(exc, match=match):
        dobkit.tf(num, den)


@pytest.mark.parametrize("dt", [-0.1, float("nan"), float("inf")])
def test_bad_sampling_time(dt):
    with pytest.raises(InvalidValueError, match="dt must be finite and > 0"):
        dobkit.tf([1.0], [1.0, 0.5], dt=dt)


def test_dt_true_is_a_type_error():
    with pytest.raises(TypeError, match="dt=True"):
        dobkit.tf([1.0], [1.0, 0.5], dt=True)


def test_division_by_zero():
    zero = dobkit.tf([0.0], [1.0])
    with pytest.raises(DivisionByZeroError, match="zero transfer function"):
        G / zero
    with pytest.raises(DivisionByZeroError):
        G / 0
    with pytest.raises(DivisionByZeroError):
        zero**-1
    with pytest.raises(DivisionByZeroError, match="singular"):
        dobkit.tf([1.0], [1.0]).feedback(1, sign=1)


def test_timebase_mixing():
    Gd = dobkit.tf([1.0], [1.0, -0.5], dt=0.1)
    Gd2 = dobkit.tf([1.0], [1.0, -0.5], dt=0.2)
    with pytest.raises(TimebaseError, match=r"continuous and dt=0\.1"):
        G + Gd
    with pytest.raises(TimebaseError, match=r"dt=0\.1 and dt=0\.2"):
        Gd * Gd2
    with pytest.raises(TimebaseError):
        Gd.feedback(G)
    # scalars adopt the timebase of the system
    assert (2 * Gd).dt == 0.1


def test_overflow_is_a_numerical_error():
    big = dobkit.tf([1e300], [1.0])
    with pytest.raises(NumericalError, match="overflow"):
        big * big


def test_mimo_is_rejected():
    with pytest.raises(DimensionError, match="SISO only"):
        dobkit.tf(ct.tf([[[1.0], [2.0]]], [[[1.0, 1.0], [1.0, 2.0]]]))


def test_bad_evaluation_points_and_tolerances():
    with pytest.raises(InvalidValueError, match="omega must be finite"):
        G.frequency_response([1.0, np.nan])
    with pytest.raises(InvalidValueError, match="s must be finite"):
        G(complex(np.inf, 0))
    with pytest.raises(InvalidValueError, match="s must be finite"):
        G(np.array([1j, np.nan]))
    with pytest.raises(InvalidValueError, match="tolerance"):
        G.minreal(tol=-1.0)
    with pytest.raises(TypeError):
        G**1.5
    with pytest.raises(InvalidValueError, match="exponent"):
        G**10**6


# --- hypothesis: garbage in, only dobkit errors or TypeError out ---------------------------

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.floats(allow_nan=True, allow_infinity=True),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.text(max_size=5),
    st.binary(max_size=5),
)
arrays = hnp.arrays(
    dtype=st.sampled_from([np.float64, np.int64, np.complex128, np.bool_, np.float32, np.uint8]),
    shape=hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=4),
)
garbage = st.one_of(
    scalars,
    arrays,
    st.lists(scalars, max_size=5),
    st.lists(st.lists(st.floats(), max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=2), scalars, max_size=2),
    st.tuples(scalars, scalars),
    st.just(G),
    st.just(ct.tf([1.0], [1.0, 2.0])),
    st.just(object()),
)

ALLOWED = (DobkitError, TypeError)


def only_allowed(fn, *args, **kwargs):
    try:
        fn(*args, **kwargs)
    except BaseException as e:
        assert isinstance(e, ALLOWED), f"{type(e).__module__}.{type(e).__name__}: {e}"


@given(garbage, garbage, garbage)
def test_constructors_with_garbage(num, den, dt):
    only_allowed(dobkit.TransferFunction, num, den, dt)
    only_allowed(dobkit.TransferFunction, num, den)
    only_allowed(dobkit.tf, num, den, dt=dt)
    only_allowed(dobkit.tf, num)
    only_allowed(dobkit.as_tf, num)


@given(garbage)
def test_operators_and_methods_with_garbage(x):
    for op in (
        lambda: G + x,
        lambda: x + G,
        lambda: G - x,
        lambda: x - G,
        lambda: G * x,
        lambda: x * G,
        lambda: G / x,
        lambda: x / G,
        lambda: G**x,
        lambda: G(x),
        lambda: G.frequency_response(x),
        lambda: G.minreal(x),
        lambda: G.feedback(x),
        lambda: G.feedback(G, x),
        lambda: G.allclose(x),
        lambda: G.coefficient_error(x),
    ):
        only_allowed(op)


@given(
    st.lists(st.floats(min_value=-1e300, max_value=1e300), min_size=1, max_size=8),
    st.lists(st.floats(min_value=-1e300, max_value=1e300), min_size=1, max_size=8),
    st.integers(-4, 4),
)
def test_extreme_but_finite_coefficients(num, den, k):
    # Finite input must never give a panic, a hang or a non-finite coefficient.
    try:
        H = dobkit.tf(num, den)
    except DobkitError:
        return
    for op in (
        lambda: H * H,
        lambda: H + H,
        lambda: H**k,
        lambda: H.minreal(),
        lambda: H.poles(),
        lambda: H.zeros(),
        lambda: H.feedback(H),
        lambda: H.frequency_response([0.0, 1.0, 1e10]),
        lambda: H.dcgain(),
        lambda: H.is_stable(),
        lambda: pickle.loads(pickle.dumps(H)),
    ):
        try:
            out = op()
        except BaseException as e:
            assert isinstance(e, ALLOWED), f"{type(e).__name__}: {e}"
            continue
        if isinstance(out, dobkit.TransferFunction):
            assert np.all(np.isfinite(out.num)) and np.all(np.isfinite(out.den))


S = dobkit.tf([1.0, 2.0], [1.0, 3.0, 5.0]).to_ss()


@given(garbage, garbage, garbage, garbage)
def test_state_space_constructors_with_garbage(a, b, c, d):
    only_allowed(dobkit.StateSpace, a, b, c, d)
    only_allowed(dobkit.ss, a, b, c, d)
    only_allowed(dobkit.ss, a)
    only_allowed(dobkit.place_observer, a, b, poles=c)
    only_allowed(dobkit.place_observer, a, b, char_poly=d)


@given(garbage, garbage)
def test_state_space_functions_with_garbage(x, y):
    for op in (
        lambda: S.similarity(x),
        lambda: S.frequency_response(x),
        lambda: dobkit.c2d(x, 0.1),
        lambda: dobkit.c2d(S, x),
        lambda: dobkit.c2d(S, 0.1, method=x),
        lambda: dobkit.c2d(S, 0.1, "tustin", prewarp=x),
        lambda: dobkit.peak_gain(x),
        lambda: dobkit.hinf_norm(x),
        lambda: dobkit.tf([1.0], [1.0, 1.0]).to_ss(x),
        lambda: dobkit.place_observer(S.A, S.C, poles=x),
        lambda: dobkit.place_observer(S.A, x, char_poly=y),
    ):
        only_allowed(op)


@given(
    hnp.arrays(
        np.float64,
        st.tuples(st.integers(1, 5), st.integers(1, 5)),
        elements=st.floats(-1e200, 1e200),
    ),
    st.floats(1e-9, 1e3),
)
def test_extreme_state_space_never_panics(a, ts):
    n = a.shape[0]
    A = a[:, :n] if a.shape[1] >= n else np.pad(a, ((0, 0), (0, n - a.shape[1])))
    try:
        sys = dobkit.ss(A, np.ones((n, 1)), np.ones((1, n)), 0.0)
    except DobkitError:
        return
    for op in (
        sys.to_tf,
        sys.poles,
        sys.zeros,
        sys.char_poly,
        sys.dcgain,
        lambda: sys.frequency_response([0.0, 1.0, 1e6]),
        lambda: dobkit.c2d(sys, ts),
        lambda: dobkit.c2d(sys, ts, "tustin"),
        lambda: dobkit.peak_gain(sys),
        lambda: dobkit.place_observer(A, np.ones((1, n)), poles=[-1.0] * n),
    ):
        only_allowed(op)
