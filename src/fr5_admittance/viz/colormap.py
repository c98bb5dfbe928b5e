"""A diverging colormap for signed force errors: blue (below setpoint), white, red (above).

Pure numpy, no matplotlib: the same colours go into meshcat vertex colours and the HTML legend.
"""

from __future__ import annotations

import numpy as np

from .._checks import finite_array, positive

__all__ = ["DIVERGING_STOPS", "diverging_colors", "hex_color", "rgb_int"]

#: Colour stops of the map at -1, -0.5, 0, 0.5, 1 (normalised error), RGB in [0, 1].
#: Close to ColorBrewer's RdBu (reversed) so that "too little force" reads cold, "too much" hot.
DIVERGING_STOPS = np.array(
    [
        [0.020, 0.188, 0.380],
        [0.263, 0.576, 0.765],
        [0.969, 0.969, 0.969],
        [0.839, 0.376, 0.302],
        [0.404, 0.000, 0.122],
    ]
)


def diverging_colors(values: np.ndarray, clim: float) -> np.ndarray:
    """Map signed values to RGB colours on the diverging map.

    Args:
        values: signed values, e.g. force error F_m - F_d [N], any shape.
        clim: the magnitude that maps to the ends of the map [N]; larger values saturate.

    Returns:
        An array of shape ``values.shape + (3,)`` with RGB in [0, 1].
    """
    clim = positive("clim", clim, "N")
    values = finite_array("values", values)
    s = np.clip(values / clim, -1.0, 1.0)
    x = (s + 1.0) * 0.5 * (len(DIVERGING_STOPS) - 1)
    stops = np.linspace(0.0, len(DIVERGING_STOPS) - 1, len(DIVERGING_STOPS))
    return np.stack([np.interp(x, stops, DIVERGING_STOPS[:, k]) for k in range(3)], axis=-1)


def rgb_int(rgb: tuple[float, float, float] | np.ndarray) -> int:
    """Return an RGB colour in [0, 1] as the 0xRRGGBB integer three.js materials use."""
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgb)
    return (r << 16) | (g << 8) | b


def hex_color(rgb: tuple[float, float, float] | np.ndarray) -> str:
    """Return an RGB colour in [0, 1] as a CSS ``#rrggbb`` string."""
    return f"#{rgb_int(rgb):06x}"
