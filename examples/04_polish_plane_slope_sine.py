"""The paper's three surfaces on the whole FR5 arm, each with AC, AAC and TD+AAC: a table.

Runs the shipped ``paper-plane``, ``paper-slope`` and ``paper-sine`` scenarios (one 0.7 m
pass at 0.1 m/s, 0.1 ms control, 50 N) with each controller through the library API:
``POLISH_SCHEMA.load`` -> ``build`` -> ``ArmLoop.run`` -> ``summarise``. The full run takes
about a minute and a half (9 x 70k ticks); smoke mode runs a 50 mm pass at 1 ms.
"""

from __future__ import annotations

import time

from _common import SMOKE
from fr5_admittance.config import scenario_path
from fr5_admittance.sim.arm_settings import POLISH_SCHEMA
from fr5_admittance.sim.scenario import build, summarise

SCENARIOS = ("paper-plane", "paper-slope", "paper-sine")
CONTROLLERS = ("AC", "AAC", "TD+AAC")
#: Smoke mode: a 50 mm pass at 1 ms (same integral gain K_I = sigma/dt = 20 1/s).
SMOKE_SETS = ("path.length=0.05", "sim.dt=0.001", "controller.ki=20.0", "sim.steady_window=0.2")


def main() -> None:
    """Run every surface with every controller and print one row each."""
    print(
        f"{'scenario':<12} {'controller':<8} {'peak [N]':>8} {'band [N]':>8} "
        f"{'path err rms [mm]':>17} {'IK median [us]':>14} {'time [s]':>8}"
    )
    for scenario in SCENARIOS:
        for kind in CONTROLLERS:
            sets = [f'controller.kind="{kind}"', *(SMOKE_SETS if SMOKE else ())]
            config = POLISH_SCHEMA.load(scenario_path(scenario), sets)
            started = time.perf_counter()
            loop = build(config)
            loop.run()
            s = summarise(loop, config["sim.steady_window"])
            print(
                f"{scenario:<12} {kind:<8} {s['peak_N']:>8.2f} {s['steady_state_band_N']:>8.3f} "
                f"{s['path_error_rms_mm']:>17.4f} {s['ik_median_us']:>14.0f} "
                f"{time.perf_counter() - started:>8.1f}"
            )


if __name__ == "__main__":
    main()
