"""Simulation: the paper's 1-D loop, the whole-arm loop, and the sensor and servo models."""

from . import paper1d
from .arm import LOG_CHANNELS, WINDUP_TOLERANCE, ArmLoop
from .arm_settings import POLISH_SCHEMA
from .log import TickLog, load_log
from .scenario import build, summarise
from .sensor import ForceTorqueSensor, pressing_force
from .servo import JointServo

__all__ = [
    "LOG_CHANNELS",
    "POLISH_SCHEMA",
    "WINDUP_TOLERANCE",
    "ArmLoop",
    "ForceTorqueSensor",
    "JointServo",
    "TickLog",
    "build",
    "load_log",
    "paper1d",
    "pressing_force",
    "summarise",
]
