"""The tracking differentiator alone: a 10 N step shaped into an overshoot-free ramp (Fig. 5).

The TD of the paper's eq. 9 turns a setpoint step into a ramp whose acceleration is bounded
by the speed factor r0 [N/s^2]; it reaches the step in about 2*sqrt(step/r0) seconds, with no
overshoot. Prints the reach times and writes ``01_td.png``.
"""

from __future__ import annotations

import math

import numpy as np

from _common import SMOKE, out_dir
from fr5_admittance.analysis.metrics import step_metrics
from fr5_admittance.analysis.paper_plots import plot_td_responses
from fr5_admittance.control import TrackingDifferentiator

STEP = 10.0  # [N]
H = 0.01  # [s] TD period, as Fig. 5
R0 = (10.0, 100.0, 1000.0)  # [N/s^2]
DURATION = 1.0 if SMOKE else 3.0  # [s]


def main() -> None:
    """Run the TD for each r0, print the reach times, write the figure."""
    ticks = int(round(DURATION / H))
    t = np.arange(ticks + 1) * H
    curves = []
    print(f"{'r0 [N/s^2]':>10}  {'reach 99 % [s]':>14}  {'2 sqrt(step/r0) [s]':>19}  overshoot")
    for r0 in R0:
        td = TrackingDifferentiator(r0, H)
        value = np.array([td.value] + [td.step(STEP) for _ in range(ticks)])
        metrics = step_metrics(t, value, STEP)
        reach = "-" if metrics.reach_time is None else f"{metrics.reach_time:.2f}"
        expected = 2.0 * math.sqrt(STEP / r0)
        print(f"{r0:>10g}  {reach:>14}  {expected:>19.2f}  {100 * metrics.overshoot:.3f} %")
        curves.append((r0, t, value))
    print(f"wrote {plot_td_responses(curves, STEP, out_dir() / '01_td.png')}")


if __name__ == "__main__":
    main()
