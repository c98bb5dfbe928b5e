"""How a run ended: one status name per outcome, its exit code and its meaning in words.

Every run (``polish``, the fault matrix, a sweep row) ends with exactly one of these. Only
``completed`` means the work was done: the tool reached the part, pressed with the force loop
engaged and polished its whole path. Exit code 2 is not a status: it is reserved for input
that is refused before anything runs.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = [
    "ABORT_STATUSES",
    "CONTACT_STATUSES",
    "EXIT_CODES",
    "EXIT_USAGE",
    "PLANT_STATUSES",
    "RETRACT_STATUSES",
    "STATUSES",
    "Status",
    "WATCHDOG_STATUSES",
    "describe",
    "exit_code",
    "status_table",
]


class Status(NamedTuple):
    """One way a run can end.

    Attributes:
        name: the status as written in logs and JSON.
        code: the process exit code of ``fr5-admittance polish``.
        meaning: what happened, in words.
    """

    name: str
    code: int
    meaning: str


#: Exit code of input refused before the run (settings, files, paths, resources).
EXIT_USAGE = 2

_TABLE = (
    Status("completed", 0, "the tool reached the part and polished the whole path in contact"),
    Status("failed", 1, "the run raised an unexpected error; the ticks run so far are saved"),
    Status(
        "aborted_force_limit",
        3,
        "the force passed safety.force_limit (or the sensor's range): the tool retracted",
    ),
    Status(
        "sensor_fault",
        4,
        "no valid F/T reading for safety.sensor_timeout: the tool retracted",
    ),
    Status("solver_failure", 5, "every QP backend failed: the arm was stopped"),
    Status("workspace_violation", 6, "the tool tip left the safety.workspace box: stopped"),
    Status("unreachable", 7, "the arm fell safety.tracking_limit behind the path: stopped"),
    Status(
        "no_contact",
        8,
        "the tool never touched the part (no force above safety.contact_force while "
        "pressing): the part is missing, lower than planned or faces away",
    ),
    Status(
        "force_not_reached",
        9,
        "the tool touched the part but never pressed with half the set force",
    ),
    Status(
        "contact_lost",
        10,
        "the tool reached the set force, then lost the part: a search past "
        "safety.max_correction found nothing, or it was out of contact on more than 5 % of "
        "the pressing ticks",
    ),
    Status(
        "safety_stop",
        11,
        "the robot controller reported a safety stop (a safety-stop input, code 99): no "
        "further command was sent, the servo stream was ended",
    ),
    Status(
        "robot_error",
        12,
        "the robot controller refused a command or reported a fault (its code and the "
        "vendor's meaning are in reason): motion was stopped",
    ),
    Status(
        "connection_lost",
        13,
        "the robot controller did not answer within fr5.timeout or closed the connection: "
        "no command was sent after that; the arm holds the last one it got, if any",
    ),
    Status(
        "deadline_missed",
        14,
        "a tick was later than realtime.max_lateness (one control period by default): safe "
        "stop, the arm held and, if in contact, retracted",
    ),
    Status(
        "robot_not_ready",
        15,
        "the robot was not ready for the run (away from the start pose, faulted, its limits "
        "tighter than the model's, a method missing): nothing moved",
    ),
    Status("interrupted", 130, "stopped by Ctrl-C (SIGINT) or SIGTERM before the path was done"),
)

STATUSES: dict[str, Status] = {status.name: status for status in _TABLE}
#: Status name -> process exit code (0 only for ``completed``).
EXIT_CODES: dict[str, int] = {status.name: status.code for status in _TABLE}
#: Statuses the safety supervisor sets while a run goes on (the run ends at once).
ABORT_STATUSES = (
    "aborted_force_limit",
    "sensor_fault",
    "solver_failure",
    "workspace_violation",
    "unreachable",
    "no_contact",
    "force_not_reached",
    "contact_lost",
)
#: Statuses after which the tool retracts along the normal before the run stops.
RETRACT_STATUSES = (
    "aborted_force_limit",
    "sensor_fault",
    "no_contact",
    "force_not_reached",
    "contact_lost",
)
#: Statuses that say the force loop never did its work (judged on the contact itself).
CONTACT_STATUSES = ("no_contact", "force_not_reached", "contact_lost")
#: Statuses a plant that talks to a robot ends a run with (it stops at once: no retract).
PLANT_STATUSES = ("safety_stop", "robot_error", "connection_lost", "robot_not_ready")
#: Statuses the real-time watchdog sets (a safe stop: hold, retract if in contact).
WATCHDOG_STATUSES = ("deadline_missed",)


def exit_code(status: str) -> int:
    """Return the exit code of ``status`` (1, as ``failed``, for a name not in the table)."""
    return EXIT_CODES.get(status, EXIT_CODES["failed"])


def describe(status: str) -> str:
    """Return the meaning of ``status`` in words (the name itself if unknown)."""
    known = STATUSES.get(status)
    return known.meaning if known else status


def status_table() -> str:
    """Return the statuses as a Markdown table (the README's, which a test keeps current)."""
    rows = ["| status | exit code | meaning |", "|---|---|---|"]
    for status in sorted(_TABLE, key=lambda s: s.code):
        rows.append(f"| `{status.name}` | {status.code} | {status.meaning} |")
        if status.code == 1:
            rows.append(
                f"| bad input (any setting, file, path, too large a run) | {EXIT_USAGE} | "
                "refused before anything runs, one `error:` line naming it |"
            )
    return "\n".join(rows)
