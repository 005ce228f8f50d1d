"""The main job and the paper identities it reports, checked against sympy."""

import subprocess
import sys
from pathlib import Path

import pytest
import sympy as sp

import dobkit
from dobkit.report import SECTIONS, TAUS

from helpers import run_isolated

s, tau, m = sp.symbols("s tau m", positive=True)


def test_eq26_and_eq30_hold_symbolically():
    # The paper's closed forms follow from Q and P_n (derived here, not read from the code).
    Q24, Pn23 = 1 / (s * tau + 1), 1 / (m * s)
    K26 = sp.cancel((1 - Q24) ** -1 * Q24 / Pn23)
    assert sp.simplify(K26 - m / tau) == 0
    Q29 = (2 * tau * s + 1) / ((tau * s) ** 3 + 2 * (tau * s) ** 2 + 2 * tau * s + 1)
    Pn28 = 1 / (m * s**2)
    K30 = sp.cancel((1 - Q29) ** -1 * Q29 / Pn28)
    assert sp.simplify(K30 - m * (2 * tau * s + 1) / (tau**3 * s + 2 * tau**2)) == 0
    # Eq. (27): inner loop with P = P_n
    L = Q24 / (1 - Q24)
    assert sp.simplify(L / (1 + L) - Q24) == 0


@pytest.mark.parametrize("tau_v", TAUS)
def test_dobkit_feedback_form_matches_closed_forms(tau_v):
    mv = 2.0
    sd = dobkit.tf("s")
    Q = 1 / (tau_v * sd + 1)
    K = ((1 - Q) ** -1 * Q * (mv * sd)).minreal()
    assert K.num.size == 1 and K.den.size == 1
    assert K.dcgain() == pytest.approx(mv / tau_v, rel=1e-14)
    ts = tau_v * sd
    Q2 = (2 * ts + 1) / (ts**3 + 2 * ts**2 + 2 * ts + 1)
    K2 = ((1 - Q2) ** -1 * Q2 * (mv * sd**2)).minreal()
    want = dobkit.tf([2 * mv * tau_v, mv], [tau_v**3, 2 * tau_v**2])
    assert K2.coefficient_error(want) <= 1e-12


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The main job, run once from the command line: its folder and the finished process."""
    out = tmp_path_factory.mktemp("report") / "r"
    proc = subprocess.run(
        [sys.executable, "-m", "dobkit", "report", "--out", str(out)],
        capture_output=True,
        text=True,
    )
    return out, proc


def test_report_writes_markdown_and_figures(report):
    out, proc = report
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "FAILED" not in proc.stdout
    text = (out / "report.md").read_text()
    assert "eq. 26" in text and "**pass**" in text
    figures = [
        line.split("figure: ", 1)[1] for line in proc.stdout.splitlines() if "figure: " in line
    ]
    assert len(figures) >= len(SECTIONS) // 2
    for fig in figures:
        assert Path(fig).stat().st_size > 10_000
        assert Path(fig).name in text


def test_command_line(report):
    _, proc = report
    assert "report written" in proc.stdout and "pass" in proc.stdout
    # progress on stderr, one line per section, in order
    lines = [line for line in proc.stderr.splitlines() if line.startswith("[")]
    n = len(SECTIONS)
    assert [line.split("]")[0] for line in lines] == [f"[{i}/{n}" for i in range(1, n + 1)]
    assert "Monte Carlo batches" in proc.stderr


def test_report_leaves_the_callers_backend_and_figures_alone(tmp_path):
    proc = run_isolated(
        f"""
        import matplotlib
        matplotlib.use("svg")
        import matplotlib.pyplot as plt
        mine = plt.figure()
        from dobkit import report
        report.feedback_form_section(__import__("pathlib").Path({str(tmp_path)!r}))
        report.time_domain_section(__import__("pathlib").Path({str(tmp_path)!r}))
        assert matplotlib.get_backend().lower() == "svg", matplotlib.get_backend()
        assert plt.fignum_exists(mine.number)
        assert plt.get_fignums() == [mine.number], plt.get_fignums()
        print("ok")
    """,
        timeout=300.0,
    )
    assert proc.returncode == 0 and "ok" in proc.stdout, proc.stderr[-2000:]
