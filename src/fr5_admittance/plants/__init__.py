"""Plants: what the controller stack drives (see :mod:`.plant`)."""

from .plant import NO_TRUTH, TRUTH_CHANNELS, Observation, Plant, PlantFault, Truth

__all__ = ["NO_TRUTH", "TRUTH_CHANNELS", "Observation", "Plant", "PlantFault", "Truth"]
