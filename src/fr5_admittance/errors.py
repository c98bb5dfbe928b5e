"""Domain exceptions: one base class, specific subclasses, messages that name the setting.

Every error a user can trigger with bad input derives from :class:`Fr5AdmittanceError`; the
command line turns those into one clear message and exit code 2, never a traceback.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "Fr5AdmittanceError",
    "InvalidParameter",
    "LimitDefinitionError",
    "ModelError",
    "NoSolutionFound",
    "UnstableSettings",
]


class Fr5AdmittanceError(Exception):
    """Base class of every error this package raises on purpose."""


#: Longest value repr in a message; longer ones (arrays) are summarised.
_REPR_LIMIT = 80


def _short(value: object) -> str:
    """``repr(value)``, or for a long one (an array, a list) its type and shape."""
    text = repr(value)
    if len(text) <= _REPR_LIMIT and "\n" not in text:
        return text
    shape = getattr(value, "shape", None)
    if shape is None and hasattr(value, "__len__"):
        shape = (len(value),)  # type: ignore[arg-type]
    return (
        f"<{type(value).__name__} of shape {tuple(shape)}>" if shape else text[:_REPR_LIMIT] + "..."
    )


class InvalidParameter(Fr5AdmittanceError, ValueError):
    """A constructor or function argument is outside what is allowed.

    Attributes:
        name: the setting's name, e.g. ``controller.b``.
        value: the offending value.
        allowed: a short description of what is allowed, e.g. ``"> 0 [N s/m]"``.
        hint: a few words more (why, or what was found).
    """

    def __init__(self, name: str, value: object, allowed: str, hint: str = "") -> None:
        self.name = name
        self.value = value
        self.allowed = allowed
        self.hint = hint
        message = f"{name} = {_short(value)} is not allowed: expected {allowed}"
        if hint:
            message += f" ({hint})"
        super().__init__(message)


class ConfigError(Fr5AdmittanceError, ValueError):
    """A scenario file or a ``--set`` override cannot be read or is not valid."""


class UnstableSettings(Fr5AdmittanceError, ValueError):
    """Controller settings that make the closed loop unstable for the given environment."""


class ModelError(Fr5AdmittanceError):
    """A robot description cannot be found or loaded, or a frame name does not exist."""


class LimitDefinitionError(Fr5AdmittanceError, ValueError):
    """A joint or Cartesian limit is inconsistent (lower above upper, wrong size, ...)."""


class NoSolutionFound(Fr5AdmittanceError):
    """The QP solver failed on an IK step.

    Attributes:
        solver: name of the backend that failed.
        problem: the QP that failed (a ``qpsolvers.Problem``), for inspection.
    """

    def __init__(self, solver: str, problem: object, reason: str = "") -> None:
        self.solver = solver
        self.problem = problem
        message = f"QP solver {solver!r} found no solution"
        if reason:
            message += f": {reason}"
        super().__init__(message)
