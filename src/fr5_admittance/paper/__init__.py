"""The paper's reproduction: its settings, its 1-D loop, its runs and its report.

``fr5-admittance paper`` is :func:`~.runs.reproduce` on :func:`~.settings.load_settings`,
reported by :mod:`.report`.
"""

from .loop import CONTROLLERS, SURFACES, Paper1DResult, paper_surface, simulate
from .runs import Reproduction, RunSummary, TDRun, estimate_run, reproduce, td_curves
from .settings import PAPER_SCHEMA, load_settings

__all__ = [
    "CONTROLLERS",
    "PAPER_SCHEMA",
    "SURFACES",
    "Paper1DResult",
    "Reproduction",
    "RunSummary",
    "TDRun",
    "estimate_run",
    "load_settings",
    "paper_surface",
    "reproduce",
    "simulate",
    "td_curves",
]
