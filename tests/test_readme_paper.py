"""The README's paper block is current, and the reproduction claims it reports hold.

One full default reproduction (the shipped ``paper.toml``) is shared by every test here.
"""

import math
from pathlib import Path

import pytest

from conftest import paper_reproduction
from fr5_admittance.paper import SURFACES
from fr5_admittance.paper.report import (
    AGREEMENT_TOLERANCE,
    readme_block,
    readme_block_of,
    to_json,
)

ROOT = Path(__file__).resolve().parents[1]
FIGURE = "docs/paper-fig9.png"


@pytest.fixture(scope="module")
def rep():
    return paper_reproduction()


def band(rep, surface, controller, variant="reference"):
    return rep.run(surface, controller, variant).metrics.steady_state_band


def peak(rep, surface, controller, variant="reference"):
    return rep.run(surface, controller, variant).metrics.peak


def test_readme_block_is_what_the_command_generates_now(rep):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme_block_of(readme) == readme_block(rep, FIGURE), (
        f"README is stale: run `fr5-admittance paper --update-readme README.md --figure {FIGURE}`"
    )


def test_readme_figure_exists_and_is_a_png():
    data = (ROOT / FIGURE).read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n")


def test_readme_explains_the_sigma_lambda_ambiguity(rep):
    block = readme_block(rep, FIGURE)
    assert "K_I = 20 1/s" in block and "K_I = 2 1/s" in block
    assert "sine band of ±3.4 N" in block


def test_fig5_reach_time_and_overshoot(rep):
    assert [c.r0 for c in rep.td] == [10.0, 100.0, 1000.0]
    for curve in rep.td:
        expected = 2.0 * math.sqrt(10.0 / curve.r0)
        assert curve.metrics.reach_time == pytest.approx(expected, rel=0.10)
        assert curve.metrics.overshoot < 1e-3


def test_slope_bands(rep):
    assert 1.15 <= band(rep, "slope", "AC") <= 1.35
    assert band(rep, "slope", "TD+AAC") <= 0.01


def test_sine_bands(rep):
    assert 3.7 <= band(rep, "sine", "AC") <= 4.2
    assert band(rep, "sine", "TD+AAC") <= 0.7


@pytest.mark.parametrize("surface", SURFACES)
def test_aac_overshoots_ac_and_td_removes_it(surface, rep):
    assert peak(rep, surface, "AAC") > peak(rep, surface, "AC")
    assert peak(rep, surface, "TD+AAC") < peak(rep, surface, "AAC")
    # the chosen r0 keeps TD+AAC within ~1 N of the setpoint
    assert rep.run(surface, "TD+AAC").metrics.overshoot <= 1.0


def test_same_ki_at_1ms_agrees_with_0p1ms(rep):
    """Agrees: every peak within 5 % of ours at 0.1 ms; every band within 5 % of ours, or of
    0.01 N (the paper's finest reported band) where ours is smaller."""
    assert rep.settings["variants.dt"] == 1e-3
    for ref in rep.runs:
        other = rep.run(ref.surface, ref.controller, "same K_I")
        assert other.dt == 1e-3 and other.sigma == pytest.approx(0.02)
        assert other.metrics.peak == pytest.approx(ref.metrics.peak, rel=AGREEMENT_TOLERANCE)
        scale = max(ref.metrics.steady_state_band, 0.01)
        assert abs(other.metrics.steady_state_band - ref.metrics.steady_state_band) <= (
            AGREEMENT_TOLERANCE * scale
        )
    agreement = to_json(rep)["agreement"]["same K_I"]
    assert agreement["peak"] <= AGREEMENT_TOLERANCE
    assert agreement["steady_state_band"] <= AGREEMENT_TOLERANCE


def test_same_sigma_at_1ms_is_the_papers_ambiguity(rep):
    # K_I = 2 1/s instead of 20: the sine band stays near 3.4 N
    assert 3.2 <= band(rep, "sine", "TD+AAC", "same sigma") <= 3.6
    assert to_json(rep)["agreement"]["same sigma"]["steady_state_band"] > AGREEMENT_TOLERANCE
