"""An FR5 controller on this machine: its XML-RPC interface over a simulated plant.

:class:`EmulatedFr5` answers the controller's calls as documented (:mod:`.controller`),
:class:`EmulatorServer` serves it over XML-RPC with injectable latency, jitter, dropped calls
and scheduled faults (:mod:`.server`, :mod:`.faults`), and :class:`EmulatedScenario` builds
them from a scenario (:mod:`.build`). ``fr5-admittance emulate`` runs it from the command line.
"""

from .build import EmulatedScenario, emulator_for
from .controller import NOT_STARTED_BLOCK, EmulatedFr5
from .faults import FAULT_KINDS, ScheduledFault, parse_fault
from .server import LOOPBACK, EmulatorServer, running

__all__ = [
    "FAULT_KINDS",
    "LOOPBACK",
    "NOT_STARTED_BLOCK",
    "EmulatedFr5",
    "EmulatedScenario",
    "EmulatorServer",
    "ScheduledFault",
    "emulator_for",
    "parse_fault",
    "running",
]
