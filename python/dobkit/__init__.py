"""dobkit: disturbance observers for rigid mechanical systems.

Design, analyse and simulate disturbance observers after Schrijver & van Dijk, "Disturbance
Observers for Rigid Mechanical Systems: Equivalence, Stability, and Design" (ASME JDSMC, 2002).
The numerics live in a Rust core (``dobkit._core``); this package adds python-control interop,
plotting and the ``python -m dobkit report`` main job.
"""

from dobkit import codegen, exceptions, robots, signals
from dobkit._core import (
    QFilter,
    StateSpace,
    TransferFunction,
    Uido,
    __version__,
    c2d,
    design_q,
    dob_loop,
    feedback_form,
    hinf_norm,
    peak_gain,
    pid,
    place_observer,
)
from dobkit._margins import Margins, frd_margins, margins, max_cutoff_for_delay
from dobkit.def_design import Check, DefDesign, design_def, stable_cutoffs
from dobkit.exceptions import *  # noqa: F403 - the hierarchy, listed once in exceptions.__all__
from dobkit.frd import (
    FrdAnalysis,
    FrdLoop,
    FrequencyData,
    NyquistVerdict,
    fit_weight,
    frd_analysis,
    frd_loop,
    multiplicative_uncertainty,
    nyquist_stability,
)
from dobkit.interop import as_system, as_tf, ss, tf, to_control
from dobkit.optimal import OptimalQ, OptimalReport, RequirementCheck, optimal_q
from dobkit.plotting import bode_plot
from dobkit.robust import (
    FastPolynomial,
    PlantFamily,
    RobustVerdict,
    fast_polynomial,
    robust_stability,
)
from dobkit.simulation import BatchResult, Loop, SimResult, simulate_batch

#: The UIDO of a DEF filter (section 3.3): :meth:`Uido.from_def`.
equivalent_uido = Uido.from_def

__all__ = [
    "__version__",
    "TransferFunction",
    "StateSpace",
    "tf",
    "ss",
    "as_tf",
    "as_system",
    "c2d",
    "place_observer",
    "design_q",
    "QFilter",
    "design_def",
    "dob_loop",
    "feedback_form",
    "DefDesign",
    "stable_cutoffs",
    "Uido",
    "equivalent_uido",
    "Loop",
    "SimResult",
    "BatchResult",
    "simulate_batch",
    "pid",
    "signals",
    "Check",
    "to_control",
    "peak_gain",
    "hinf_norm",
    "exceptions",
    "codegen",
    "Margins",
    "margins",
    "max_cutoff_for_delay",
    "frd_margins",
    "PlantFamily",
    "RobustVerdict",
    "robust_stability",
    "FastPolynomial",
    "fast_polynomial",
    "FrequencyData",
    "FrdLoop",
    "FrdAnalysis",
    "frd_analysis",
    "frd_loop",
    "NyquistVerdict",
    "nyquist_stability",
    "multiplicative_uncertainty",
    "fit_weight",
    "optimal_q",
    "OptimalQ",
    "OptimalReport",
    "RequirementCheck",
    "bode_plot",
    "robots",
    *exceptions.__all__,
]
