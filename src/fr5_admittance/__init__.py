"""fr5-admittance: force-controlled robotic polishing on the FAIRINO FR5.

Sub-packages: ``control`` (TD, AC, AAC, TD+AAC, stability), ``robot`` (Pinocchio models),
``ik`` (QP differential IK), ``world`` (surfaces, contact), ``planning`` (polishing paths),
``sim`` (1-D paper loop, whole-arm loop, sensor and servo models), ``analysis`` (metrics,
plots), ``viz`` (meshcat).
"""

from .errors import (
    ConfigError,
    Fr5AdmittanceError,
    InvalidParameter,
    LimitDefinitionError,
    ModelError,
    NoSolutionFound,
    UnstableSettings,
)

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "Fr5AdmittanceError",
    "InvalidParameter",
    "LimitDefinitionError",
    "ModelError",
    "NoSolutionFound",
    "UnstableSettings",
    "__version__",
]
