"""What the report's sections share.

The :class:`Section` record, the paper's example plants and filters, and the figure helpers
(figures the report owns, so a caller's pyplot state is left alone).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import dobkit
from dobkit import TransferFunction

#: Time constants swept by the report, the whole scale range of docs/numerics.md.
TAUS = (1e-5, 1e-3, 1e-1, 1.0, 1e2)
#: Moving mass of the paper's examples, kg.
MASS = 2.0


@dataclass
class Section:
    """One section of the report: Markdown body, figure files and terminal summary lines."""

    title: str
    body: str
    figures: list[str] = field(default_factory=list)
    summary: list[str] = field(default_factory=list)
    ok: bool = True


def _figure(**kw):
    """A figure the report owns, and its one axis.

    It is not registered with pyplot, so a caller's backend and open figures are left alone.
    """
    from matplotlib.figure import Figure

    fig = Figure(**kw)
    return fig, fig.subplots()


def _save(fig, path: Path, figures: list[str]) -> None:
    """Writes ``fig`` and closes it (only it) if pyplot knows it."""
    fig.savefig(path, dpi=120)
    figures.append(path.name)
    import matplotlib.pyplot as plt

    if plt.fignum_exists(fig.number if hasattr(fig, "number") else -1):
        plt.close(fig)


def _eq24(tau: float, m: float) -> tuple[TransferFunction, TransferFunction]:
    s = dobkit.tf("s")
    return 1 / (tau * s + 1), 1 / (m * s)


def _eq29(tau: float, m: float) -> tuple[TransferFunction, TransferFunction]:
    s = dobkit.tf("s")
    ts = tau * s
    return (2 * ts + 1) / (ts**3 + 2 * ts**2 + 2 * ts + 1), 1 / (m * s**2)


def _feedback_block(Q: TransferFunction, Pn: TransferFunction) -> TransferFunction:
    """(1 - Q)^-1 Q Pn^-1 of Fig. 4, by plain algebra and an explicit minreal."""
    return ((1 - Q) ** -1 * Q * Pn**-1).minreal()


def _fmt(values) -> str:
    return "[" + ", ".join(f"{float(x):.6g}" for x in values) + "]"


def _line_figure(
    path: Path,
    figures: list[str],
    lines: Sequence[tuple[Any, Any, str]],
    *,
    xlabel: str,
    ylabel: str,
    logy: bool = False,
    logx: bool = False,
    legend_size: int = 8,
) -> None:
    """Write one axis of ``(x, y, label)`` lines to ``path`` (appended to ``figures``).

    Nothing without matplotlib.
    """
    try:
        fig, ax = _figure(figsize=(7, 3.2))
    except ImportError:
        return
    for x, y, label in lines:
        (ax.semilogy if logy else ax.plot)(x, y, label=label, lw=0.8)
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=legend_size)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    _save(fig, path, figures)
