"""Analysis: force-tracking metrics and the paper's figures."""

from .metrics import (
    REACH_FRACTION,
    RISE_HIGH,
    RISE_LOW,
    SETTLING_BAND,
    ForceMetrics,
    StepMetrics,
    force_metrics,
    step_metrics,
)

__all__ = [
    "REACH_FRACTION",
    "RISE_HIGH",
    "RISE_LOW",
    "SETTLING_BAND",
    "ForceMetrics",
    "StepMetrics",
    "force_metrics",
    "step_metrics",
]
