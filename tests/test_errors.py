"""Bad input gets a typed dobkit error naming the value (or TypeError), never a panic."""

import pickle

import control as ct
import numpy as np
import pytest

import dobkit
from dobkit import (
    DimensionError,
    DivisionByZeroError,
    DobkitError,
    InvalidValueError,
    NumericalError,
    TimebaseError,
)
from dobkit import signals as sg

from helpers import controllers, two_link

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


@pytest.mark.parametrize("bad", [10**12, 2**62, 2**64, 6 * 10**6, -1])
def test_unbounded_orders_are_refused_before_any_allocation(bad):
    P = dobkit.tf([1.0], [2.0, 0.0, 0.0])
    with pytest.raises(dobkit.InvalidValueError, match="integrators"):
        dobkit.design_q(P, cutoff=1.0, integrators=bad)
    with pytest.raises(dobkit.InvalidValueError, match="relative_degree"):
        dobkit.design_q(P, cutoff=1.0, relative_degree=bad)
    with pytest.raises(dobkit.InvalidValueError, match="integrators"):
        dobkit.Uido(P, integrators=bad, cutoff=1.0)


def test_orders_up_to_the_limit_work():
    P = dobkit.tf([1.0], [1.0, 0.0])
    q = dobkit.design_q(P, cutoff=1.0, integrators=30, relative_degree=30)
    assert q.den.size - 1 == 59
    with pytest.raises(dobkit.InvalidValueError, match="n_q"):
        dobkit.design_q(P, cutoff=1.0, integrators=40, relative_degree=40)


def test_division_by_zero_is_also_a_zero_division_error():
    assert issubclass(dobkit.DivisionByZeroError, ZeroDivisionError)
    assert issubclass(dobkit.DivisionByZeroError, dobkit.DobkitError)
    with pytest.raises(ZeroDivisionError):
        dobkit.tf([1.0], [1.0, 1.0]) / dobkit.tf([0.0], [1.0])
    assert pickle.loads(pickle.dumps(dobkit.DivisionByZeroError("x"))).args == ("x",)


def _wrong_calls():
    import math

    import dobkit.mujoco as dm

    P = dobkit.tf([1.0], [0.5, 0.0, 0.0])
    loop = dobkit.Loop(
        P, dob=dobkit.design_q(P, cutoff=200.0), controller=dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3)
    )
    t = np.linspace(0.0, 0.01, 11)
    traj = dobkit.robots.Trajectory.sinusoid(c=(0.1, -0.2), a=0.3, w=(1.0, 2.0))
    ctl = controllers(traj)[0]
    D = dobkit.design_def(P, cutoff=100.0, controller=dobkit.pid(400.0, 0.0, 40.0, tau_f=1e-3))
    family = {"plants": lambda k: dobkit.tf([1.0], [k, 0.0, 0.0]), "parameters": {"k": (0.4, 0.6)}}
    return {
        "saturation=''": (lambda: loop.simulate(t, saturation=""), TypeError),
        "d=['a']": (lambda: loop.simulate(t, d=["a"]), TypeError),
        "signals.step('s')": (lambda: sg.step("s"), TypeError),
        "stable_cutoffs(cutoffs='x')": (lambda: dobkit.stable_cutoffs(P, [P], "x"), TypeError),
        "equivalent_uido([1.0], P)": (lambda: dobkit.equivalent_uido([1.0], P), TypeError),
        "from_mujoco(42)": (lambda: dm.from_mujoco(42), TypeError),
        "run_controller(controller=None)": (
            lambda: dm.run_controller(*dm.load(two_link()), None, t_final=1.0),
            TypeError,
        ),
        "simulate_batch([None], t)": (lambda: dobkit.simulate_batch([None], t), TypeError),
        "run_controller(t_final=nan)": (
            lambda: dm.run_controller(*dm.load(two_link()), ctl, t_final=math.nan),
            dobkit.InvalidValueError,
        ),
        "run_controller(t_final=inf)": (
            lambda: dm.run_controller(*dm.load(two_link()), ctl, t_final=math.inf),
            dobkit.InvalidValueError,
        ),
        "run_controller(t_final=-1)": (
            lambda: dm.run_controller(*dm.load(two_link()), ctl, t_final=-1.0),
            dobkit.InvalidValueError,
        ),
        "robust_stability(grid=0)": (
            lambda: D.robust_stability(**family, grid=0),
            dobkit.InvalidValueError,
        ),
        "mujoco.load(timestep=-1)": (
            lambda: dm.load(two_link(), timestep=-1),
            dobkit.InvalidValueError,
        ),
        "threads=2**64": (
            lambda: dobkit.simulate_batch([loop], t, threads=2**64),
            dobkit.InvalidValueError,
        ),
        "relative_degree=2**63": (
            lambda: dobkit.design_q(P, cutoff=1.0, relative_degree=2**63),
            dobkit.InvalidValueError,
        ),
        "allclose(rtol=nan)": (lambda: P.allclose(P, rtol=math.nan), dobkit.InvalidValueError),
        "poles of 1/(1e-320 s + 1)": (
            lambda: dobkit.tf([1.0], [1e-320, 1.0]).poles(),
            dobkit.NumericalError,
        ),
    }


WRONG = _wrong_calls()


@pytest.mark.parametrize("name", WRONG)
def test_wrong_input_gets_the_right_error(name):
    call, exc = WRONG[name]
    with pytest.raises(exc) as info:
        call()
    assert type(info.value) is not ValueError  # a dobkit error or TypeError, never bare
