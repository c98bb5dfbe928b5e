"""Persistent QP backends for :class:`~fr5_admittance.ik.solver.DiffIK`.

Each backend solves ``min 1/2 v^T H v + c^T v  s.t.  lower <= [v; G v] <= upper`` for a
fixed size (``nv`` variables, ``m`` general rows; ``lower`` and ``upper`` stack the box on
``v`` and the rows' bounds, daqp's own convention), keeping the solver alive between control
periods: OSQP is set up once with a fixed sparsity (dense upper-triangular ``P``, ``A`` = the
identity stacked on ``G``) and then only updated and warm-started; proxsuite's dense proxqp
is initialised once and updated with warm start; daqp is a single C call; any other qpsolvers
backend goes through ``qpsolvers.solve_problem`` (rebuilt every call: slow, but available).
"""

from __future__ import annotations

import abc
import ctypes
from functools import partial
from typing import NamedTuple

import numpy as np
import qpsolvers
import scipy.sparse as sparse

from ..errors import InvalidParameter
from .problem import one_sided_rows
from .settings import PROXQP_EPS, SOLVER_SETTINGS

__all__ = [
    "Backend",
    "BackendResult",
    "DaqpBackend",
    "OsqpBackend",
    "ProxqpBackend",
    "QpsolversBackend",
    "available",
    "make_backend",
    "osqp_raw_api_supported",
]

#: Methods of OSQP's extension solver object that the fast path calls.
_OSQP_RAW_API = ("update_data_vec", "update_data_mat", "solve", "info", "solution")
#: OSQP versions whose extension object the fast path was written against and tested on
#: ([first, last) as (major, minor)); any other version takes the public ``update``/``solve``.
_OSQP_RAW_VERSIONS = ((1, 0), (2, 0))


def _version_tuple(text: str) -> tuple[int, ...]:
    """``"1.0.4"`` -> ``(1, 0, 4)``; stops at the first part that is not a number."""
    parts = []
    for part in text.split("."):
        digits = "".join(ch for ch in part if ch.isdigit())
        if not digits or digits != part:
            if digits and part.startswith(digits):
                parts.append(int(digits))
            break
        parts.append(int(digits))
    return tuple(parts)


def osqp_raw_api_supported(version: str) -> bool:
    """True if the OSQP ``version`` is one the fast path through its extension object knows."""
    first, last = _OSQP_RAW_VERSIONS
    return first <= _version_tuple(version)[:2] < last


class BackendResult(NamedTuple):
    """What a backend returns: ``x`` (``None`` on failure), a status text, the iterations."""

    x: np.ndarray | None
    status: str
    iterations: int


# by position through the C-level tuple.__new__ for the persistent backends' per-period
# answers: the NamedTuple's constructor is a Python call of about 1,200 instructions
_new_result = partial(tuple.__new__, BackendResult)


class Backend(abc.ABC):
    """A QP solver kept alive across control periods, for ``nv`` variables and ``m`` rows.

    Args:
        nv: number of variables.
        m: number of general rows ``l <= G v <= u`` (0 for a pure box).
        settings: backend keyword settings over our defaults.
    """

    name = ""

    def __init__(self, nv: int, m: int, settings: dict[str, object] | None = None) -> None:
        self.nv = nv
        self.m = m
        self.settings = {**SOLVER_SETTINGS.get(self.name, {}), **(settings or {})}

    @abc.abstractmethod
    def solve(
        self,
        H: np.ndarray,
        c: np.ndarray,
        G: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> BackendResult:
        """Solve the QP; ``G`` is ``m x nv``, ``lower`` and ``upper`` have ``nv + m`` entries.

        A missing bound is a large finite number (:data:`~fr5_admittance.ik.problem.
        UNBOUNDED_VELOCITY`), never an infinity.
        """

    def reset(self) -> None:  # noqa: B027 - stateless backends need no reset
        """Drop warm-start information (the next solve starts cold)."""


class OsqpBackend(Backend):
    """A persistent ``osqp.OSQP``: set up once, then ``update(Px=, q=, l=, u=, Ax=)`` per call."""

    name = "osqp"

    def __init__(self, nv: int, m: int, settings: dict[str, object] | None = None) -> None:
        super().__init__(nv, m, settings)
        import osqp

        self._osqp_module = osqp
        self._osqp_version = getattr(osqp, "__version__", "0")
        self.settings.setdefault("warm_starting", True)
        self.settings.pop("raise_error", None)  # a solve() argument, not a setup() one
        rows, cols = np.triu_indices(nv)
        order = np.lexsort((rows, cols))  # CSC: column by column, rows ascending
        self._p_rows, self._p_cols = rows[order], cols[order]
        # H.take(_p_flat) gathers P's data: cheaper than H[rows, cols]
        self._p_flat = self._p_rows * nv + self._p_cols
        self._Ax = np.zeros((nv, 1 + m))  # column j of A = [e_j; G[:, j]]
        self._Ax[:, 0] = 1.0
        self._G_columns = self._Ax[:, 1:]  # G.T lands here
        self._solver = None
        self._raw = None
        self._solved = osqp.SolverStatus.OSQP_SOLVED
        self._interrupted = osqp.SolverStatus.OSQP_SIGINT

    def _setup(self, Px: np.ndarray, c: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        nv, m = self.nv, self.m
        # Built directly in CSC so the data order is exactly that of Px and self._Ax.
        P = sparse.csc_matrix(
            (Px, self._p_rows, np.r_[0, np.cumsum(np.arange(1, nv + 1))]), shape=(nv, nv)
        )
        a_rows = np.concatenate([np.r_[j, nv + np.arange(m)] for j in range(nv)])
        A = sparse.csc_matrix(
            (self._Ax.ravel(), a_rows, np.arange(0, nv * (1 + m) + 1, 1 + m)),
            shape=(nv + m, nv),
        )
        solver = self._osqp_module.OSQP()
        solver.setup(P, c, A, lower, upper, **self.settings)
        self._solver = solver
        # Fast path, fenced: the Python wrapper's update() and solve() cost ~35 us per call in
        # bookkeeping (bounds re-clipping, derivative caches, an info namespace); the
        # extension object it wraps takes the same data directly. It is private, so it is
        # used only on the OSQP versions it was written for, and only if it has every method
        # called; anything else takes the public path below.
        raw = getattr(solver, "_solver", None)
        known = osqp_raw_api_supported(self._osqp_version)
        self._raw = raw if known and all(hasattr(raw, k) for k in _OSQP_RAW_API) else None

    def solve(self, H, c, G, lower, upper) -> BackendResult:
        """Update the persistent OSQP problem and solve it, warm-started."""
        Px = H.take(self._p_flat)
        if self.m:
            np.copyto(self._G_columns, G.T)
        Ax = self._Ax.ravel() if self.m else None
        if self._solver is None:
            self._setup(Px, c, lower, upper)
        elif self._raw is not None:
            self._raw.update_data_vec(q=c, l=lower, u=upper)
            self._raw.update_data_mat(P_x=Px, P_i=None, A_x=Ax, A_i=None)
        elif self.m:
            self._solver.update(Px=Px, q=c, l=lower, u=upper, Ax=Ax)
        else:
            self._solver.update(Px=Px, q=c, l=lower, u=upper)
        if self._raw is not None:
            self._raw.solve()
            info, x = self._raw.info, self._raw.solution.x
        else:
            result = self._solver.solve(raise_error=False)
            info, x = result.info, result.x
        if info.status_val == self._interrupted:
            # OSQP listens for SIGINT while it solves and takes a Ctrl-C meant for the run as
            # its own stop signal; hand it back, or the fallback would solve on and the run
            # would ignore the user (seen in tests/test_sigint.py once ticks got fast)
            raise KeyboardInterrupt("interrupted while OSQP was solving")
        solved = info.status_val == self._solved
        return _new_result((np.array(x) if solved else None, str(info.status), int(info.iter)))

    def reset(self) -> None:
        """Forget the previous solution (the next call sets OSQP up again)."""
        self._solver = None


class ProxqpBackend(Backend):
    """A persistent proxsuite ``proxqp.dense.QP`` with box constraints, warm-started."""

    name = "proxqp"

    def __init__(self, nv: int, m: int, settings: dict[str, object] | None = None) -> None:
        super().__init__(nv, m, settings)
        from proxsuite import proxqp

        self._proxqp = proxqp
        self._qp = None

    def _init(self, H, c, G, lower, upper) -> None:
        proxqp = self._proxqp
        nv = self.nv
        qp = proxqp.dense.QP(nv, 0, self.m, True)
        qp.settings.eps_abs = float(self.settings.get("eps_abs", PROXQP_EPS))
        qp.settings.eps_rel = float(self.settings.get("eps_rel", 0.0))
        qp.settings.verbose = bool(self.settings.get("verbose", False))
        C, c_lower, c_upper = (G, lower[nv:], upper[nv:]) if self.m else (None, None, None)
        qp.init(H, c, None, None, C, c_lower, c_upper, lower[:nv], upper[:nv])
        self._qp = qp

    def _warm_start(self) -> None:
        # Only once a result exists: proxsuite 0.8 crashes when asked to warm-start from none.
        self._qp.settings.initial_guess = self._proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT

    def solve(self, H, c, G, lower, upper) -> BackendResult:
        """Update the persistent proxqp problem and solve it, warm-started."""
        first = self._qp is None
        nv = self.nv
        if first:
            self._init(H, c, G, lower, upper)
        elif self.m:
            self._qp.update(
                H=H, g=c, C=G, l=lower[nv:], u=upper[nv:], l_box=lower[:nv], u_box=upper[:nv]
            )
        else:
            self._qp.update(H=H, g=c, l_box=lower, u_box=upper)
        self._qp.solve()
        if first:
            self._warm_start()
        info = self._qp.results.info
        solved = info.status == self._proxqp.QPSolverOutput.PROXQP_SOLVED
        x = np.array(self._qp.results.x) if solved else None
        return _new_result((x, str(info.status), int(info.iter)))

    def reset(self) -> None:
        """Forget the previous solution (the next call initialises proxqp again)."""
        self._qp = None


class DaqpBackend(Backend):
    """daqp, a dual active-set solver in C: one call per period (its set-up is negligible)."""

    name = "daqp"

    def __init__(self, nv: int, m: int, settings: dict[str, object] | None = None) -> None:
        super().__init__(nv, m, settings)
        import daqp

        self._daqp = daqp
        self._sense = np.zeros(nv + m, dtype=ctypes.c_int)
        self._no_rows = np.zeros((0, nv))
        self._status: dict[int, str] = {}

    def solve(self, H, c, G, lower, upper) -> BackendResult:
        """Solve with daqp: its own layout (box bounds first, then the rows of ``G``)."""
        self._sense.fill(0)  # every constraint an inequality, cold start
        x, _, exitflag, info = self._daqp.solve(
            H, c, G if self.m else self._no_rows, upper, lower, self._sense, **self.settings
        )
        status = self._status.get(exitflag)
        if status is None:
            status = self._status[exitflag] = f"exitflag {exitflag}"
        return _new_result((x if exitflag > 0 else None, status, int(info["iterations"])))


class QpsolversBackend(Backend):
    """Any other qpsolvers backend, through ``qpsolvers.solve_problem`` (no persistence)."""

    def __init__(
        self, name: str, nv: int, m: int, settings: dict[str, object] | None = None
    ) -> None:
        self.name = name
        super().__init__(nv, m, settings)

    def solve(self, H, c, G, lower, upper) -> BackendResult:
        """Build a ``qpsolvers.Problem`` (two-sided rows as two one-sided ones) and solve it."""
        nv = self.nv
        G_, h_ = one_sided_rows(G, lower[nv:], upper[nv:]) if self.m else (None, None)
        problem = qpsolvers.Problem(H, c, G_, h_, lb=lower[:nv], ub=upper[:nv])
        solution = qpsolvers.solve_problem(problem, solver=self.name, **self.settings)
        found = solution.found and solution.x is not None
        return BackendResult(
            np.asarray(solution.x, dtype=float) if found else None,
            "found" if found else "not found",
            -1,
        )


_PERSISTENT: dict[str, type[Backend]] = {
    "osqp": OsqpBackend,
    "proxqp": ProxqpBackend,
    "daqp": DaqpBackend,
}


def available() -> list[str]:
    """Return the backend names usable here (installed qpsolvers backends)."""
    return list(qpsolvers.available_solvers)


def make_backend(name: str, nv: int, m: int, settings: dict[str, object] | None = None) -> Backend:
    """Return a backend by name: persistent for osqp, proxqp, daqp; qpsolvers for the rest."""
    if name not in qpsolvers.available_solvers:
        raise InvalidParameter("solver", name, "an installed QP backend: " + ", ".join(available()))
    if name in _PERSISTENT:
        return _PERSISTENT[name](nv, m, settings)
    return QpsolversBackend(name, nv, m, settings)
