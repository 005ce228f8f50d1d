"""Interop with python-control, and agreement with it where it is right (well-scaled systems)."""

import control as ct
import numpy as np
import pytest

import dobkit

from helpers import stable_poly


@pytest.mark.parametrize("seed", range(40))
def test_frequency_response_matches_python_control(seed):
    rng = np.random.default_rng(seed)
    order = int(rng.integers(1, 7))
    den, _ = stable_poly(rng, order)
    # Zeros off the imaginary axis (either half plane) keep |G(jw)| away from 0, so relative
    # error is meaningful.
    nz = int(rng.integers(0, order + 1))
    zeros = rng.uniform(0.3, 8.0, nz) * rng.choice([-1.0, 1.0], nz)
    num = np.real(np.poly(zeros)) * rng.uniform(0.5, 5.0) if nz else [rng.uniform(0.5, 5.0)]
    w = np.logspace(-2, 2, 300)
    G = dobkit.tf(num, den)
    ours = G.frequency_response(w)
    theirs = ct.tf(num, den)(1j * w)
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=0)
    # __call__ on arrays agrees as well and keeps the shape
    grid = (1j * w).reshape(30, 10)
    np.testing.assert_allclose(G(grid), theirs.reshape(30, 10), rtol=1e-12)


def test_discrete_frequency_response_matches_python_control():
    num, den, dt = [0.2, 0.1], [1.0, -1.2, 0.5], 0.01
    w = np.linspace(0.1, np.pi / dt, 200)
    ours = dobkit.tf(num, den, dt=dt).frequency_response(w)
    theirs = ct.tf(num, den, dt)(np.exp(1j * w * dt))
    np.testing.assert_allclose(ours, theirs, rtol=1e-12)


def test_to_control_round_trip_and_timebase():
    G = dobkit.tf([2.0, 1.0], [1e-4, 3.0, 1.0])
    c = G.to_control()
    assert isinstance(c, ct.TransferFunction)
    np.testing.assert_array_equal(c.num[0][0], G.num)
    np.testing.assert_array_equal(c.den[0][0], G.den)
    back = dobkit.tf(c)
    np.testing.assert_array_equal(back.num, G.num)
    np.testing.assert_array_equal(back.den, G.den)
    Gd = dobkit.tf([1.0], [1.0, -0.5], dt=0.1)
    assert Gd.to_control().dt == 0.1
    assert dobkit.tf(Gd.to_control()).dt == 0.1
    assert G.to_control().dt == 0


def test_mixed_arithmetic_returns_dobkit_objects():
    G = dobkit.tf([1.0], [1.0, 1.0])
    H = ct.tf([2.0], [1.0, 3.0])
    for expr in (G * H, H * G, G + H, H + G, G - H, H - G, G / H):
        assert isinstance(expr, dobkit.TransferFunction)
    # control.TransferFunction.__truediv__ raises TypeError for foreign types instead of
    # returning NotImplemented, so `H / G` cannot reach dobkit; dobkit.tf(H) / G is the way.
    with pytest.raises(TypeError):
        H / G
    w = np.array([0.1, 1.0, 10.0])
    np.testing.assert_allclose((H * G).frequency_response(w), (H * ct.tf(G.to_control()))(1j * w))
    np.testing.assert_allclose((H - G).frequency_response(w), (H - G.to_control())(1j * w))
    np.testing.assert_allclose(
        (dobkit.tf(H) / G).frequency_response(w), (H / G.to_control())(1j * w)
    )
    # numpy scalars defer to dobkit's reflected operators
    assert isinstance(np.float64(2.0) * G, dobkit.TransferFunction)
    assert isinstance(np.int64(2) + G, dobkit.TransferFunction)


def test_as_tf_forms():
    c = ct.tf([1.0], [1.0, 2.0])
    for form in (c, ([1.0], [1.0, 2.0]), dobkit.tf([1.0], [1.0, 2.0])):
        assert dobkit.as_tf(form).allclose(dobkit.tf([1.0], [1.0, 2.0]), rtol=0)
    assert dobkit.as_tf(3.0).dcgain() == 3.0
    s = dobkit.tf("s")
    assert (1 / (s + 2)).allclose(dobkit.tf(c), rtol=0)
    z = dobkit.tf("z", dt=0.5)
    assert (1 / z).dt == 0.5


def test_mimo_control_objects_are_rejected():
    mimo = ct.tf([[[1.0], [1.0]]], [[[1.0, 1.0], [1.0, 2.0]]])
    with pytest.raises(dobkit.DimensionError, match="SISO only"):
        dobkit.tf(mimo)
    with pytest.raises(dobkit.DimensionError, match="SISO only"):
        dobkit.tf([1.0], [1.0, 1.0]) * mimo


def test_dcgain_is_the_limit_at_a_common_factor_of_s():
    num, den = [1.0, 0.0], [1.0, 3.0, 0.0]  # s / (s (s + 3)) -> 1/3 (python-control: nan)
    assert dobkit.tf(num, den).dcgain() == pytest.approx(1.0 / 3.0, rel=1e-15)


def test_import_does_not_need_control():
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['control'] = None\n"
        "import dobkit\n"
        "G = dobkit.tf([1], [1, 1]) * 2.0\n"
        "assert 'control' not in sys.modules or sys.modules['control'] is None\n"
        "print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "ok"
