"""The main job: ``python -m dobkit report`` runs the paper's examples end to end.

Each capability contributes one section function ``(out_dir) -> Section`` in a module of this
package; :data:`SECTIONS` lists them in paper order. The report folder holds ``report.md`` and
the PNG figures.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import dobkit
from dobkit._batch import progress_callback
from dobkit.report._common import MASS, TAUS, Section
from dobkit.report.batches import batch_section
from dobkit.report.def_design import def_design_section
from dobkit.report.digital import digital_section
from dobkit.report.feedback_form import feedback_form_section
from dobkit.report.optimal import optimal_section
from dobkit.report.peak_gain import peak_gain_section
from dobkit.report.robots import robot_section
from dobkit.report.robots_extended import robots_extended_section
from dobkit.report.robust import robust_section
from dobkit.report.state_space import state_space_section
from dobkit.report.time_domain import time_domain_section
from dobkit.report.uido import uido_section

__all__ = [
    "MASS",
    "SECTIONS",
    "TAUS",
    "Section",
    "batch_section",
    "def_design_section",
    "digital_section",
    "feedback_form_section",
    "optimal_section",
    "peak_gain_section",
    "robot_section",
    "robots_extended_section",
    "robust_section",
    "run",
    "state_space_section",
    "time_domain_section",
    "uido_section",
]

#: Report sections in paper order; each capability adds its own.
SECTIONS: list[Callable[[Path], Section]] = [
    def_design_section,
    feedback_form_section,
    peak_gain_section,
    state_space_section,
    time_domain_section,
    batch_section,
    digital_section,
    robust_section,
    optimal_section,
    uido_section,
    robot_section,
    robots_extended_section,
]


def run(out_dir: str | Path = "dobkit-report", *, progress: Any = None) -> list[Section]:
    """Runs every section, writes ``out_dir/report.md`` and the figures, returns the sections.

    ``progress`` is called as ``progress(done, total, section)`` after each section (or is
    True for a tqdm bar, as the batches take it).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if callable(progress):
        report = progress
    else:
        bar = progress_callback(progress, len(SECTIONS))
        report = None if bar is None else (lambda done, total, sec: bar(done))
    t0 = time.perf_counter()
    sections = []
    for section in SECTIONS:
        sections.append(section(out))
        if report:
            report(len(sections), len(SECTIONS), sections[-1])
    elapsed = time.perf_counter() - t0
    lines = [
        "# dobkit report",
        "",
        "Schrijver & van Dijk, *Disturbance Observers for Rigid Mechanical Systems: Equivalence, "
        "Stability, and Design*, ASME JDSMC 124 (2002), computed end to end with dobkit "
        f"{dobkit.__version__} on built-in defaults in {elapsed:.2f} s.",
        "",
    ]
    for sec in sections:
        lines += [f"## {sec.title}", "", sec.body, ""]
        lines += [f"![{name}]({name})" for name in sec.figures]
        lines.append("")
    (out / "report.md").write_text("\n".join(lines))
    return sections
