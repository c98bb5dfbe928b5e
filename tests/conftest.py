"""Shared by the closed-loop tests: each shipped scenario x controller runs once a session."""

from __future__ import annotations

import signal
import time

from fr5_admittance.runs import load_scenario, summary_of

# The Ctrl-C tests need Ctrl-C as a user's shell gives it. A job started in the background of
# a non-interactive shell (`make test &`, some CI runners) inherits SIGINT *ignored*; Python
# then never installs its handler, a SIGINT does nothing, and so would the programs these
# tests start (an ignored signal stays ignored across exec). Put Python's own handler back.
signal.signal(signal.SIGINT, signal.default_int_handler)

_RUNS: dict[tuple[str, ...], tuple] = {}


def arm_run(scenario: str, controller: str, plant: str | None = None):
    """Run a shipped scenario with a controller (on a plant: the scenario's by default) once a
    session; return (config, loop, summary).

    The summary is built exactly as ``run_scenario`` and ``polish --json`` build it.
    """
    key = (scenario, controller) if plant is None else (scenario, controller, plant)
    if key not in _RUNS:
        from fr5_admittance.sim.scenario import build

        config = load_scenario(scenario, controller, plant=plant)
        loop = build(config)
        start = time.perf_counter()
        loop.run()
        _RUNS[key] = (config, loop, summary_of(loop, scenario, config, time.perf_counter() - start))
    return _RUNS[key]


_PAPER: list = []


def paper_reproduction():
    """The default paper reproduction (shipped settings), run once a session."""
    if not _PAPER:
        from fr5_admittance.paper import load_settings, reproduce

        _PAPER.append(reproduce(load_settings()))
    return _PAPER[0]
