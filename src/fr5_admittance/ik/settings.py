"""Named defaults for QP backends, shared by :func:`solve_ik` and :class:`DiffIK`."""

from __future__ import annotations

__all__ = ["DEFAULT_SOLVER", "SOLVER_SETTINGS", "VIOLATION_TOLERANCE"]

#: The default backend (the design names OSQP).
DEFAULT_SOLVER = "osqp"

#: Largest limit violation accepted from a backend before clipping [rad/s]. At the FR5's
#: 8 ms period it is 8e-8 rad of position; anything beyond it means the solve failed.
VIOLATION_TOLERANCE = 1e-5

#: OSQP's own tolerances: tight enough that its solutions meet VIOLATION_TOLERANCE before
#: clipping (its defaults, 1e-3, violate bounds by ~1e-4). Polishing off: it prints on every
#: solve and costs time for no gain at these tolerances.
OSQP_EPS = 1e-7

#: proxqp's absolute tolerance: its default (1e-5 through qpsolvers) lets rows be violated by
#: ~1e-5; this one meets VIOLATION_TOLERANCE with room to spare.
PROXQP_EPS = 1e-9

#: Per-backend keyword settings handed to qpsolvers (and mirrored by the persistent backends).
SOLVER_SETTINGS: dict[str, dict[str, object]] = {
    "osqp": {
        "eps_abs": OSQP_EPS,
        "eps_rel": OSQP_EPS,
        "polishing": False,
        "verbose": False,
        "raise_error": False,  # failures are ours to report (NoSolutionFound)
    },
    "proxqp": {"eps_abs": PROXQP_EPS, "eps_rel": 0.0, "verbose": False},
}
