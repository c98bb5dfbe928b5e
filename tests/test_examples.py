"""Every example runs in smoke mode (``FR5_EXAMPLES_SMOKE=1``) and prints what it promises."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

#: Example -> text its output must contain.
EXPECTED = {
    "01_tracking_differentiator.py": ["reach 99 %", "01_td.png"],
    "02_paper_1d_comparison.py": ["TD+AAC", "02_slope.png"],
    "03_ik_to_pose.py": ["position error", "0.3000 rad from it"],
    "04_polish_plane_slope_sine.py": ["paper-sine   TD+AAC"],
    "05_freeform_meshcat.py": ["freeform TD+AAC: peak", "05_freeform.html"],
    "06_fr5_experiment.py": ["AAC", "TD+AAC"],
    "07_custom_controller.py": ["TD+PI     completed", "PI        completed"],
}


def test_every_numbered_example_is_listed_and_in_the_readme():
    scripts = sorted(p.name for p in EXAMPLES.glob("[0-9][0-9]_*.py"))
    assert scripts == sorted(EXPECTED)
    readme = (EXAMPLES / "README.md").read_text(encoding="utf-8")
    for name in scripts:
        assert f"({name})" in readme
        first = (EXAMPLES / name).read_text(encoding="utf-8").split('"""')[1].splitlines()[0]
        assert first.endswith(".") and len(first) > 20  # one line saying what it shows


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_example_runs_in_smoke_mode(name, tmp_path):
    env = dict(os.environ, FR5_EXAMPLES_SMOKE="1", FR5_EXAMPLES_OUT=str(tmp_path), MPLBACKEND="Agg")
    result = subprocess.run(
        [sys.executable, str(EXAMPLES / name)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    assert result.returncode == 0, result.stderr
    for text in EXPECTED[name]:
        assert text in result.stdout
    for line in result.stdout.splitlines():
        if line.startswith("wrote "):
            written = Path(line.removeprefix("wrote "))
            assert written.is_file() and written.resolve().is_relative_to(tmp_path.resolve())
