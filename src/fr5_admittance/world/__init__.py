"""Workpiece surfaces (height, normal, signed distance), workpieces, contact and stiffness."""

from .contact import DEFAULT_SLIP_SPEED, ContactState, SpringContact, wrench_about
from .cylinder import CylinderSection
from .height_map import HeightMap
from .plane import InclinedPlane, Plane
from .sine import SineSurface
from .stiffness import ConstantStiffness, HardSpot, PaperStiffness, Stiffness, as_stiffness
from .surface import Surface, as_transform
from .workpiece import Workpiece

__all__ = [
    "DEFAULT_SLIP_SPEED",
    "ConstantStiffness",
    "ContactState",
    "CylinderSection",
    "HardSpot",
    "HeightMap",
    "InclinedPlane",
    "PaperStiffness",
    "Plane",
    "SineSurface",
    "SpringContact",
    "Stiffness",
    "Surface",
    "Workpiece",
    "as_stiffness",
    "as_transform",
    "wrench_about",
]
