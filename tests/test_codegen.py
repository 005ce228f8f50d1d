"""The generated C estimator, compiled with the machine's cc, against dobkit's own estimator.

And that estimator against an independent 50-digit recursion of the exact design.
"""

from __future__ import annotations

import ctypes
import subprocess
from pathlib import Path

import mpmath as mp
import numpy as np
import pytest
from mp_reference import mp_lfilter, mp_z_poly

import dobkit
from dobkit import InvalidValueError, TimebaseError

HARNESS = """
#include "{name}.h"
void run({t} *y, {t} *u, {t} *out, long n)
{{
    {name}_state s;
    long k;
    {name}_init(&s);
    for (k = 0; k < n; ++k) out[k] = {name}_step(&s, y[k], u[k]);
}}
"""


def compile_estimator(code, real, tmp_path):
    c_type = {"double": "double", "float": "float"}[real]
    code.write(tmp_path)
    (tmp_path / "harness.c").write_text(HARNESS.format(name=code.name, t=c_type))
    lib = tmp_path / f"lib{code.name}.so"
    cmd = [
        "cc",
        "-std=c99",
        "-Wall",
        "-Wextra",
        "-Werror",
        "-O2",
        "-shared",
        "-fPIC",
        "-o",
        str(lib),
        str(tmp_path / f"{code.name}.c"),
        str(tmp_path / "harness.c"),
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    so = ctypes.CDLL(str(lib))
    np_type = {"double": np.float64, "float": np.float32}[real]

    def run(y, u):
        y, u = np.ascontiguousarray(y, np_type), np.ascontiguousarray(u, np_type)
        out = np.empty_like(y)
        ptr = ctypes.POINTER({"double": ctypes.c_double, "float": ctypes.c_float}[real])
        so.run(
            y.ctypes.data_as(ptr),
            u.ctypes.data_as(ptr),
            out.ctypes.data_as(ptr),
            ctypes.c_long(y.size),
        )
        return out

    return run


def fourth_order_dob(ts=1e-4, hz=200.0):
    """A 4th-order DOB: 1/(m s^2) sampled by ZOH (its sampling zero at -1 in N_u), n_i = 3."""
    plant = dobkit.c2d(dobkit.tf([1.0], [0.5, 0.0, 0.0]), ts)
    q = dobkit.design_q(plant, cutoff=2 * np.pi * hz, integrators=3)
    assert q.order == 4
    return plant, q


def signals(n, seed=1):
    rng = np.random.default_rng(seed)
    t = np.arange(n)
    y = np.cumsum(np.cumsum(rng.normal(size=n))) * 1e-6 + np.sin(2 * np.pi * t / 5000)
    u = rng.normal(size=n) + np.sign(np.sin(2 * np.pi * t / 3000))
    return y, u


RUST_MAIN = """
mod dob;
use std::io::Read;
fn main() {
    let mut raw = Vec::new();
    std::io::stdin().read_to_end(&mut raw).unwrap();
    let v: Vec<f64> = raw.chunks(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect();
    let (y, u) = v.split_at(v.len() / 2);
    let mut s = dob::State::new();
    let out: Vec<u8> = y.iter().zip(u).flat_map(|(a, b)| s.step(*a, *b).to_le_bytes()).collect();
    use std::io::Write;
    std::io::stdout().write_all(&out).unwrap();
}
"""


def test_rust_module_is_no_std_and_runs_the_same_numbers(tmp_path):
    _, q = fourth_order_dob()
    (tmp_path / "dob.rs").write_text(dobkit.codegen.to_rust(q))
    # a no_std library crate compiles it, with warnings as errors
    (tmp_path / "lib.rs").write_text("#![no_std]\npub mod dob;\n")
    subprocess.run(
        ["rustc", "--edition", "2021", "--crate-type", "rlib", "-D", "warnings", "-O",
         "--out-dir", str(tmp_path), str(tmp_path / "lib.rs")],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    (tmp_path / "main.rs").write_text(RUST_MAIN)
    exe = tmp_path / "run"
    subprocess.run(
        ["rustc", "--edition", "2021", "-O", "-o", str(exe), str(tmp_path / "main.rs")],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    y, u = signals(20_000)
    data = np.concatenate([y, u]).astype("<f8").tobytes()
    out = subprocess.run([str(exe)], input=data, capture_output=True, check=True).stdout
    got = np.frombuffer(out, dtype="<f8")
    want = dobkit.codegen.estimate(q, y, u)
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))


def test_c_double_is_dobkit_to_1e_12(tmp_path):
    _, q = fourth_order_dob()
    code = dobkit.codegen.to_c(q, name="servo_dob")
    assert "servo_dob_state" in code.header and "malloc" not in code.source
    assert "#include <math.h>" not in code.source
    run = compile_estimator(code, "double", tmp_path)
    y, u = signals(100_000)
    want = dobkit.codegen.estimate(q, y, u)
    got = run(y, u)
    assert np.max(np.abs(got - want)) <= 1e-12 * np.max(np.abs(want))


@pytest.mark.parametrize(
    "plant, ts, useful",
    [
        # velocity input, 1/(m s): Q P_n^-1 = m s Q differentiates once
        (dobkit.tf([1.0], [0.5, 0.0]), 1e-3, True),
        (dobkit.tf([1.0], [0.5, 0.0]), 1e-4, True),
        # position input, 1/(m s^2): it differentiates twice; in single precision that loses
        # a few percent on these signals, and the bound says so
        (dobkit.tf([1.0], [0.5, 0.0, 0.0]), 1e-3, False),
    ],
)
def test_c_float_is_within_the_derived_bound(tmp_path, plant, ts, useful):
    q = dobkit.design_q(dobkit.c2d(plant, ts), cutoff=2 * np.pi * 20, integrators=2)
    run = compile_estimator(dobkit.codegen.to_c(q, name="dobf", real="float"), "float", tmp_path)
    rng = np.random.default_rng(3)
    n = 100_000
    t = np.arange(n) * ts
    y = np.sin(2 * np.pi * t) + 1e-3 * rng.normal(size=n)
    u = np.cos(2 * np.pi * 3 * t) + rng.normal(size=n)
    want = dobkit.codegen.estimate(q, y, u)
    got = run(y, u).astype(np.float64)
    err = float(np.max(np.abs(got - want)))
    bound = dobkit.codegen.float_error_bound(q, y, u)
    assert err <= bound, (err, bound)
    if useful:  # the bound says something: well below the signal, within 1e4 of the error
        assert bound <= 1e-2 * np.max(np.abs(want)) and bound <= 1e4 * err, (err, bound)


def mp_estimate(q, plant, y, u):
    """d_hat by the difference equations of the exact design, in 50 digits.

    The two blocks ``Q P_n^-1 = qn pd / (qd pn)`` and ``-Q z`` are rebuilt from Q's delta
    coefficients and the plant's z coefficients as rationals in z and run as direct-form
    recursions: nothing of dobkit's realisation is used.
    """
    with mp.workdps(50):
        qn, qd = mp_z_poly(q.delta_num, q.dt), mp_z_poly(q.delta_den, q.dt)
        pn = [mp.mpf(float(v)) for v in plant.num[::-1]]
        pd = [mp.mpf(float(v)) for v in plant.den[::-1]]

        def mul(a, b):
            out = [mp.mpf(0)] * (len(a) + len(b) - 1)
            for i, x in enumerate(a):
                for j, v in enumerate(b):
                    out[i + j] += x * v
            return out

        gy = mp_lfilter(mul(qn, pd), mul(qd, pn), y)
        gu = mp_lfilter([-v for v in [mp.mpf(0), *qn]], qd, u)
        return np.array([float(a + b) for a, b in zip(gy, gu, strict=True)])


@pytest.mark.parametrize("ts", [1e-3, 1e-4])
def test_estimator_matches_the_exact_recursion(ts):
    plant, q = fourth_order_dob(ts=ts)
    y, u = signals(1500, seed=2)
    want = mp_estimate(q, plant, y, u)
    got = dobkit.codegen.estimate(q, y, u)
    assert np.max(np.abs(got - want)) <= 1e-9 * np.max(np.abs(want))


def test_constant_input_disturbance_is_estimated():
    # y of the ZOH plant for a step d at the plant input (u = 0): d_hat -> 1 (n_i >= 1)
    _, q = fourth_order_dob(ts=1e-4, hz=50.0)
    n = 40_000
    y = (np.arange(n) * 1e-4) ** 2  # 1/(0.5 s^2): y = t^2 for a unit step
    d = dobkit.codegen.estimate(q, y, np.zeros(n))
    assert abs(d[-1] - 1.0) <= 1e-8


def test_bad_input(tmp_path):
    _, q = fourth_order_dob()
    for name in ("", "2dob", "my-dob", "float"):
        with pytest.raises(InvalidValueError, match="C identifier"):
            dobkit.codegen.to_c(q, name=name)
    with pytest.raises(InvalidValueError, match="real"):
        dobkit.codegen.to_c(q, real="half")  # type: ignore[arg-type]
    qc = dobkit.design_q(dobkit.tf([1.0], [1.0, 0.0]), cutoff=10.0)
    with pytest.raises(TimebaseError, match="discrete"):
        dobkit.codegen.to_c(qc)
    with pytest.raises(InvalidValueError, match="rho_q = 0"):
        dobkit.codegen.to_c(dobkit.c2d(qc, 0.01, "tustin"))
    with pytest.raises(TypeError, match="QFilter"):
        dobkit.codegen.to_c(dobkit.tf([1.0], [1.0, 0.5], 0.1))  # type: ignore[arg-type]
    with pytest.raises(dobkit.DimensionError):
        dobkit.codegen.estimate(q, [1.0, 2.0], [1.0])
    h, c = dobkit.codegen.to_c(q).write(tmp_path / "out")
    assert h.read_text().startswith("/*") and c.name == "dob.c"
    assert not Path(tmp_path / "out" / "harness.c").exists()
