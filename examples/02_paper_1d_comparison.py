"""AC, AAC and TD+AAC on the paper's 1-D slope: the TD removes AAC's overshoot (Fig. 8).

The 1-D model of Section V.A: a tool pressed at 50 N on a surface that rises at 10 mm/s, with
the paper's time-varying stiffness. Plain admittance control (AC) lags the slope by b*v; the
adaptive law (AAC) removes that error but overshoots at the start; shaping the setpoint with
the TD (TD+AAC) keeps both. Prints peak and steady band per controller, writes ``02_slope.png``.
"""

from __future__ import annotations

from _common import SMOKE, out_dir
from fr5_admittance.analysis.metrics import force_metrics
from fr5_admittance.analysis.paper_plots import plot_force_tracking
from fr5_admittance.control import make_controller
from fr5_admittance.paper import CONTROLLERS, paper_surface, simulate

DT = 1e-4  # [s] control period (the reproduction's 0.1 ms)
FORCE = 50.0  # [N]
DURATION = 3.0 if SMOKE else 20.0  # [s]
WINDOW = 1.0 if SMOKE else 5.0  # [s] final window for the steady band
GAINS = dict(m=1.0, b=125.0, dt=DT, sigma=0.002, r0=500.0)  # paper V.A (r0: ours)


def main() -> None:
    """Run the three controllers on the slope, print the table, write the figure."""
    surface = paper_surface("slope", slope_rate=0.01)
    curves = {}
    print(f"{'controller':<8}  {'peak [N]':>8}  {'steady band [N]':>15}")
    for kind in CONTROLLERS:
        options = dict(GAINS)
        if kind == "AC":
            options.pop("sigma")
        if kind != "TD+AAC":
            options.pop("r0")
        controller = make_controller(kind, **options)
        result = simulate(controller, f_desired=FORCE, duration=DURATION, surface=surface)
        metrics = force_metrics(result.t, result.force, FORCE, WINDOW)
        print(f"{kind:<8}  {metrics.peak:>8.2f}  {metrics.steady_state_band:>15.3f}")
        curves[kind] = (result.t, result.force)
    path = plot_force_tracking(
        "AC / AAC / TD+AAC on the slope", curves, FORCE, out_dir() / "02_slope.png"
    )
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
