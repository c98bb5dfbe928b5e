"""The paper's FR5 polishing experiment (Section V.B) simulated: AAC vs TD+AAC peak force.

``fr5-experiment``: 10 N on a steel part through a pad (about 6000 N/m) at the FR5's 8 ms
ServoJ period, with sensor noise, a force filter and a servo lag. The paper measured a
15.8 N peak with AAC and 12 N with TD+AAC; the TD's ramp takes the overshoot away.
"""

from __future__ import annotations

from _common import SMOKE
from fr5_admittance.config import scenario_path
from fr5_admittance.sim.arm_settings import POLISH_SCHEMA
from fr5_admittance.sim.scenario import build, summarise

PAPER_PEAK = {"AAC": 15.8, "TD+AAC": 12.0}  # [N] Section V.B
#: Smoke mode: two 20 mm passes.
SMOKE_SETS = ("path.length=0.02", "path.width=0.02", "sim.steady_window=1.0")


def main() -> None:
    """Run the experiment with AAC and with TD+AAC and print their peaks."""
    print(f"{'controller':<8} {'peak [N]':>8} {'paper [N]':>9} {'band [N]':>8} {'rms [N]':>8}")
    for kind in PAPER_PEAK:
        sets = [f'controller.kind="{kind}"', *(SMOKE_SETS if SMOKE else ())]
        config = POLISH_SCHEMA.load(scenario_path("fr5-experiment"), sets)
        loop = build(config)
        loop.run()
        s = summarise(loop, config["sim.steady_window"])
        print(
            f"{kind:<8} {s['peak_N']:>8.2f} {PAPER_PEAK[kind]:>9.1f} "
            f"{s['steady_state_band_N']:>8.3f} {s['rms_N']:>8.3f}"
        )


if __name__ == "__main__":
    main()
