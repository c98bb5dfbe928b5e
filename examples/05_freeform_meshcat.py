"""A raster over a curved part in meshcat: watch it live, or export a self-contained HTML.

The ``freeform`` scenario (a convex cylinder section, TD+AAC at 1 ms, 20 N): the tool axis
follows the surface normal from pass to pass. ``--live`` opens a local meshcat server, prints
its URL and draws the arm and the force arrow while the loop runs (then waits for Enter);
by default, and in smoke mode, the run is written as ``05_freeform.html`` (time slider under
"Animations", executed path coloured by force error F - F_d).
"""

from __future__ import annotations

import argparse

from _common import SMOKE, out_dir
from fr5_admittance.config import scenario_path
from fr5_admittance.sim.arm_settings import POLISH_SCHEMA
from fr5_admittance.sim.scenario import build, summarise
from fr5_admittance.viz.run import live_view_for, replay_loop

#: Smoke mode: two 20 mm passes, a short dwell, 2 ms control (same K_I).
SMOKE_SETS = (
    "path.length=0.02",
    "path.width=0.025",
    "path.dwell=0.5",
    "sim.dt=0.002",
    "sim.steady_window=0.5",
)


def main() -> None:
    """Run the freeform scenario, live in meshcat or exported to HTML."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--live", action="store_true", help="show the run in meshcat as it goes")
    args = parser.parse_args()
    live = args.live and not SMOKE
    config = POLISH_SCHEMA.load(scenario_path("freeform"), SMOKE_SETS if SMOKE else ())
    loop = build(config)
    view = live_view_for(loop) if live else None  # prints the meshcat URL on stderr
    loop.run(on_tick=view)
    s = summarise(loop, config["sim.steady_window"])
    print(
        f"freeform TD+AAC: peak {s['peak_N']:.2f} N, band ±{s['steady_state_band_N']:.3f} N, "
        f"path error rms {s['path_error_rms_mm']:.4f} mm, {loop.log.count} ticks"
    )
    if view is not None:
        print(f"frames sent: {view.view.frames_sent}; open {view.url}")
        input("press Enter to stop the meshcat server ")
        view.close()
    else:
        print(f"wrote {replay_loop(loop, out_dir() / '05_freeform.html')}")


if __name__ == "__main__":
    main()
