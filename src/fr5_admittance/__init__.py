"""fr5-admittance: force-controlled robotic polishing on the FAIRINO FR5.

Sub-packages: ``control`` (TD, AC, AAC, TD+AAC, stability, the controller registry),
``robot`` (Pinocchio models), ``ik`` (QP differential IK), ``world`` (surfaces, contact),
``planning`` (polishing paths), ``stack`` (the controller stack), ``plants`` (what it drives),
``paper`` (the paper's reproduction), ``sim`` (arm scenarios, sensor and servo models),
``analysis`` (metrics, plots), ``viz`` (meshcat).

The extension points are here: :func:`register_controller`, :func:`register_surface`,
:func:`register_plant` (each adds one named entry, selectable by ``controller.kind``,
``surface.kind``, ``plant.kind``), and :func:`run_scenario` runs one scenario in memory and
returns the summary ``polish --json`` prints.
"""

from ._lazy import lazy_getattr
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

#: The extension points, loaded on first use (``import fr5_admittance`` stays light, so the
#: command line starts, and answers Ctrl-C, at once).
_LAZY = {
    "Setting": "config",
    "setting": "config",
    "register_controller": "control.registry",
    "register_plant": "plants.registry",
    "register_surface": "world.registry",
    "run_scenario": "runs",
}


__getattr__ = lazy_getattr(__name__, _LAZY)


__all__ = [
    "ConfigError",
    "Fr5AdmittanceError",
    "InvalidParameter",
    "LimitDefinitionError",
    "ModelError",
    "NoSolutionFound",
    "Setting",
    "UnstableSettings",
    "__version__",
    "register_controller",
    "register_plant",
    "register_surface",
    "run_scenario",
    "setting",
]
