"""Report section: a Monte Carlo batch of DOB loops with a failing member, and its chunks."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

import dobkit
from dobkit import signals as sg
from dobkit.report._common import MASS, Section, _line_figure


def batch_section(out_dir: Path) -> Section:
    """A 2001-run mass study in which one true plant is too stiff for the step: kept going."""
    rng = np.random.default_rng(7)
    P_n = dobkit.tf([1.0], [MASS, 0.0, 0.0])
    Q = dobkit.design_q(P_n, integrators=2, cutoff=100.0)
    C = dobkit.pid(kp=1e3, kd=60.0, tau_f=1e-3)
    masses = rng.uniform(0.7 * MASS, 1.3 * MASS, 2000)
    loops = [dobkit.Loop(dobkit.tf([1.0], [m, 0.0, 0.0]), nominal=P_n, dob=Q, controller=C)
             for m in masses]  # fmt: skip
    # one member with an unmodelled pole at 1e7 rad/s: fixed-step RK4 at 1 ms must refuse it
    stiff = dobkit.Loop(
        dobkit.tf([1.0], [1e-7 * MASS, MASS, 0.0]), nominal=P_n, dob=Q, controller=C
    )
    loops.insert(1000, stiff)
    mass = np.insert(masses, 1000, MASS)  # per run
    t = np.linspace(0.0, 1.0, 1001)
    inputs: dict[str, Any] = dict(
        r=sg.sine(0.01, omega=6.0),
        d=[sg.step(0.5, t0=0.5), sg.Friction(coulomb=0.3, smoothing=1e-3)],
        method="rk4",
        signals=("e",),
    )
    try:
        dobkit.simulate_batch(loops, t, **inputs)
        raised = "no error (unexpected)"
    except dobkit.NumericalError as e:
        raised = str(e).split(";")[0]
    t0 = time.perf_counter()
    batch = dobkit.simulate_batch(loops, t, on_error="nan", **inputs)
    elapsed = time.perf_counter() - t0
    seen: list[int] = []
    chunked = dobkit.simulate_batch(
        loops, t, on_error="nan", chunk_size=250, progress=lambda done, n: seen.append(done),
        **inputs,
    )  # fmt: skip
    same = bool(np.array_equal(chunked.e, batch.e, equal_nan=True))
    kept = [i for i in range(len(loops)) if i not in batch.failed]
    peak = np.abs(batch.e[kept]).max(axis=1)
    worst = kept[int(np.argmax(peak))]
    ok = batch.failed == [1000] and same and np.isnan(batch.e[1000]).all() and seen[-1] == 2001
    figures: list[str] = []
    _line_figure(
        out_dir / "batch_errors.png",
        figures,
        [
            (t, batch.e[0], f"run 0, m = {mass[0]:.3g} kg"),
            (t, batch.e[worst], f"largest error, run {worst}, m = {mass[worst]:.3g} kg"),
        ],
        xlabel="t [s]",
        ylabel="e [m]",
    )
    body = f"""\
The DOB loop of Fig. 2 on 2001 true plants: masses drawn in [{0.7 * MASS:g}, {1.3 * MASS:g}] kg
about the nominal m = {MASS:g} kg, plus one member (run 1000) with an unmodelled pole at
1e7 rad/s, which makes its loop too stiff for fixed-step RK4 at 1 ms. Each run has a load
step, smoothed Coulomb friction and a sine reference, 1 s at 1 kHz.

- `on_error="raise"` (the default) stops the batch: `{raised}`.
- `on_error="nan"` keeps the other 2000 runs ({elapsed:.2f} s in all); `status[1000]` is
  `{batch.status[1000][:70]}...`, and that run's signals are NaN. Failed runs:
  {batch.failed}.
- The same batch in chunks of 250 runs with a progress callback (as on a Dask cluster with
  `client=`, which the tests run on a two-worker LocalCluster) is bit-identical:
  **{"yes" if same else "NO"}**; the callback saw {len(seen)} updates.
- Largest |e| over the kept runs: {peak.max():.3g} m (median {np.median(peak):.3g} m).

**{"pass" if ok else "FAIL"}**.
"""
    summary = [
        f"Monte Carlo batch, 2001 loops, one stiff: failed {batch.failed}, 2000 kept, chunks "
        f"bit-identical: {same} ({'pass' if ok else 'FAIL'})"
    ]
    return Section("Monte Carlo batches: the error policy", body, figures, summary, ok)
