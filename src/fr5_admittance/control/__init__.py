"""Force control without a robot inside: TD (fhan), AC, AAC, TD+AAC and stability analysis.

Every controller follows :class:`ForceController`: ``step(f_desired, f_measured) -> e`` with
forces positive when pressing and ``e`` [m] along the surface's outward normal.
"""

# ruff: noqa: E402
from .registry import CONTROLLERS as _CONTROLLERS

# Discover the built-in controllers before any of their modules registers one: each module
# is then imported with its siblings complete, and the kinds come in their modules' order
# (AC, AAC, then the rest) whichever module a user imports first.
_CONTROLLERS.names()

from .adaptive import AdaptiveAdmittanceController
from .admittance import AdmittanceController
from .controller import ForceController
from .factory import CONTROLLER_KINDS, make_controller
from .shaped import SetpointShapedController
from .stability import (
    StabilityReport,
    check_stability,
    discrete_loop_matrices,
    discrete_spectral_radius,
    max_stable_sigma,
    paper_sigma_bound,
    routh_ki_bound,
)
from .td import R0_UNITS, TrackingDifferentiator, fhan, fhan_branchless, fhan_printed

__all__ = [
    "CONTROLLER_KINDS",
    "R0_UNITS",
    "AdaptiveAdmittanceController",
    "AdmittanceController",
    "ForceController",
    "SetpointShapedController",
    "StabilityReport",
    "TrackingDifferentiator",
    "check_stability",
    "discrete_loop_matrices",
    "discrete_spectral_radius",
    "fhan",
    "fhan_branchless",
    "fhan_printed",
    "make_controller",
    "max_stable_sigma",
    "paper_sigma_bound",
    "routh_ki_bound",
]
