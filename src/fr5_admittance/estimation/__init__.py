"""Online estimation of the contact: stiffness and surface position (RLS), surface normal.

No robot inside: the stack feeds :class:`ContactEstimator` what it measured each tick and
hands the :class:`ContactEstimate` to the controllers that use one; the 1-D loop does the
same with its own numbers.
"""

from .estimator import (
    ESTIMATION_SETTINGS,
    NO_PATH,
    ContactEstimate,
    ContactEstimator,
    estimator_from,
)
from .normal import NormalEstimator
from .rls import ContactRLS
from .slope import SlopeTracker

__all__ = [
    "ESTIMATION_SETTINGS",
    "NO_PATH",
    "ContactEstimate",
    "ContactEstimator",
    "ContactRLS",
    "NormalEstimator",
    "SlopeTracker",
    "estimator_from",
]
