"""What dobkit's time responses share with python-control's ``TimeResponseData``.

A response names its signals (``input_labels``, ``output_labels``) and stacks them as
``(n_signals, len(time))`` arrays (``inputs``, ``outputs``), python-control's layout. From
those this mixin derives ``time``, ``to_pandas()``, ``to_control()`` and the notebook
summary, so that the loop's and the robots' results behave alike.
"""

from __future__ import annotations

import html
from typing import Any

import numpy as np
import numpy.typing as npt


class TimeResponse:
    """The shared part of :class:`~dobkit.SimResult` and :class:`~dobkit.robots.RobotResult`.

    Subclasses provide ``t``, ``output_labels`` and ``outputs`` (and ``input_labels`` and
    ``inputs`` when the run had inputs).
    """

    t: npt.NDArray[np.float64]
    #: What a summary calls the response.
    _title = "response"

    @property
    def time(self) -> npt.NDArray[np.float64]:
        """The time points, s (python-control's name for ``t``)."""
        return self.t

    @property
    def input_labels(self) -> tuple[str, ...]:
        """The inputs' names (none by default)."""
        return ()

    @property
    def inputs(self) -> npt.NDArray[np.float64]:
        """The inputs as one ``(n_inputs, len(t))`` array."""
        return np.empty((0, self.t.size))

    @property
    def output_labels(self) -> tuple[str, ...]:
        """The outputs' names, one per row of :attr:`outputs`."""
        raise NotImplementedError

    @property
    def outputs(self) -> npt.NDArray[np.float64]:
        """The outputs as one ``(n_outputs, len(t))`` array."""
        raise NotImplementedError

    def to_pandas(self) -> Any:
        """A ``pandas.DataFrame``: a ``time`` column, then one column per input and output.

        The columns of python-control's ``TimeResponseData.to_pandas``; imports pandas.
        """
        import pandas as pd

        columns: dict[str, Any] = {"time": self.t}
        columns.update(zip(self.input_labels, self.inputs, strict=True))
        columns.update(zip(self.output_labels, self.outputs, strict=True))
        return pd.DataFrame(columns)

    def to_control(self) -> Any:
        """The same response as a ``control.TimeResponseData`` (imports python-control).

        python-control's plots and ``to_pandas`` then apply: ``result.to_control().plot()``.
        """
        import control

        inputs = self.inputs if self.input_labels else None
        return control.TimeResponseData(
            self.t,
            self.outputs,
            inputs=inputs,
            issiso=len(self.output_labels) == 1 and len(self.input_labels) <= 1,
            output_labels=list(self.output_labels),
            input_labels=list(self.input_labels) if self.input_labels else None,
            title=self._title,
        )

    def _summary_rows(self) -> list[tuple[str, str, str, str]]:
        """``(signal, min, max, rms)`` per input and output, as formatted strings."""
        rows = []
        labels = (*self.input_labels, *self.output_labels)
        values = np.vstack([self.inputs, self.outputs]) if labels else np.empty((0, 0))
        for name, v in zip(labels, values, strict=True):
            finite = v[np.isfinite(v)]
            if finite.size == 0:
                rows.append((name, "nan", "nan", "nan"))
                continue
            rms = float(np.sqrt(np.mean(finite**2)))
            rows.append((name, f"{finite.min():.4g}", f"{finite.max():.4g}", f"{rms:.4g}"))
        return rows

    def _span(self) -> str:
        t = self.t
        if t.size == 0:
            return "no samples"
        step = f", step {t[1] - t[0]:.4g} s" if t.size > 1 else ""
        return f"{t.size} samples, t = {t[0]:.4g} .. {t[-1]:.4g} s{step}"

    def __repr__(self) -> str:
        labels = ", ".join(self.output_labels) or "none"
        return f"{type(self).__name__}({self._span()}; outputs: {labels})"

    def _repr_html_(self) -> str:
        rows = "".join(
            "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
            for row in self._summary_rows()
        )
        return (
            f"<p><b>{html.escape(type(self).__name__)}</b>: {html.escape(self._span())}</p>"
            "<table><thead><tr><th>signal</th><th>min</th><th>max</th><th>rms</th></tr>"
            f"</thead><tbody>{rows}</tbody></table>"
        )
