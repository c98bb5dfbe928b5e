"""Package hygiene: every public name exists, every README link and path is real, the CLI
registers every sub-command and turns usage errors into exit code 2."""

from __future__ import annotations

import importlib
import pkgutil
import re
from pathlib import Path

import pytest

import fr5_admittance
from fr5_admittance.cli import COMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[1]


def _modules():
    yield fr5_admittance.__name__
    for info in pkgutil.walk_packages(fr5_admittance.__path__, fr5_admittance.__name__ + "."):
        if not info.name.endswith("__main__"):  # importing it runs the command line
            yield info.name


@pytest.mark.parametrize("name", sorted(_modules()))
def test_every_name_in_all_exists(name):
    module = importlib.import_module(name)
    for public in getattr(module, "__all__", ()):
        assert hasattr(module, public), f"{name}.__all__ names {public!r}, which is missing"


@pytest.mark.parametrize("readme", ["README.md", "examples/README.md", "robots/fr5_urdf/README.md"])
def test_readme_links_point_to_files_that_exist(readme):
    path = ROOT / readme
    text = path.read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)#\s]+)\)", text)
    assert links or readme != "README.md"
    for link in links:
        if link.startswith(("http://", "https://")):
            continue
        assert (path.parent / link).exists(), f"{readme} links to missing {link}"


def test_readme_paths_in_backticks_exist():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for candidate in re.findall(
        r"`((?:src|tests|examples|robots|benchmarks|docs)/[^`*\s]+)`", text
    ):
        assert (ROOT / candidate).exists(), f"README names missing {candidate}"


def test_every_sub_command_is_registered():
    parser = build_parser()
    choices = next(a for a in parser._actions if a.dest == "command").choices
    assert set(COMMANDS) == set(choices)


def test_usage_errors_exit_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["polish"])  # --scenario is required
    assert exit_info.value.code == 2
    assert "error:" in capsys.readouterr().err
    assert main(["polish", "--scenario", "no-such-scenario"]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_readme_status_table_is_the_status_list():
    from fr5_admittance._readme import block_of
    from fr5_admittance.status import status_table

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    block = block_of(text, "statuses")
    assert block.splitlines()[1:-1] == status_table().splitlines()


def test_readme_settings_block_is_what_the_command_generates_now():
    from fr5_admittance.commands.settings import readme_block, readme_block_of, rows

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert readme_block_of(text) == readme_block(rows()), (
        "README is stale: run `fr5-admittance settings --update-readme README.md`"
    )


def test_every_setting_is_listed_once_with_what_it_allows():
    from fr5_admittance.commands.settings import rows

    listing = rows()
    keys = [row["key"] for row in listing]
    assert len(keys) == len(set(keys))
    assert {"servo.tau", "surface.slope_rate", "sim.duration", "controller.b"} <= set(keys)
    assert not any(k.startswith(("sim.servo", "env.slope", "env.sine")) for k in keys)
    shared = {row["key"] for row in listing if row["used_by"] == "arm, paper"}
    assert {"servo.tau", "servo.delay_ticks", "surface.sine_period", "td.r0"} <= shared
    assert all(row["allowed"] for row in listing)
