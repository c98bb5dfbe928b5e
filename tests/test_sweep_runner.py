"""Sweeps on a real Dask LocalCluster: rows equal lone runs, a lost worker loses no run, an
interrupted sweep resumes to the same table, Ctrl-C on the command line keeps what finished."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from distributed import Client, LocalCluster

from fr5_admittance.errors import Fr5AdmittanceError
from fr5_admittance.runs import SUMMARY_KEYS, run_scenario
from fr5_admittance.sweep.plan import plan_runs
from fr5_admittance.sweep.runner import run_sweep
from fr5_admittance.sweep.spec import parse_spec
from fr5_admittance.sweep.table import TIMING_COLUMNS, decode, read_results

ROOT = Path(__file__).resolve().parents[1]
#: A tiny polishing run (~1100 ticks at 8 ms, ~0.6 s): 1 cm of path after a 0.3 s dwell.
TINY = {"path.length": 0.01, "path.dwell": 0.3, "sim.steady_window": 0.3}


def _arm_spec(axes, controllers=("AC", "TD+AAC"), **more):
    fixed = {k: v for k, v in TINY.items() if k not in axes}
    table = {"base": "fr5-experiment", "controllers": list(controllers), "set": fixed, "axes": axes}
    return parse_spec({**table, **more}, "tiny.toml")


@pytest.fixture(scope="module")
def client():
    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    with Client(cluster) as c:
        yield c
    cluster.close()


def _rows(folder):
    table = read_results(folder)
    return [{k: v for k, v in row.items() if k not in TIMING_COLUMNS} for row in table.to_pylist()]


def test_a_sweep_row_equals_the_same_run_done_alone(client, tmp_path):
    spec = _arm_spec(
        {"env.stiffness": [6000.0, 1e6], "sim.steady_window": [0.3, 50.0]},
        controllers=("AC", "TD+AAC"),
    )
    report = run_sweep(spec, tmp_path / "s", client=client, progress=False, say=lambda _: None)
    assert report.done == 8 and not report.interrupted
    rows = [decode(row) for row in read_results(tmp_path / "s").to_pylist()]
    assert [r["run_index"] for r in rows] == list(range(8))
    statuses = {}
    for run, row in zip(plan_runs(spec), rows, strict=True):
        assert row["run_id"] == run.run_id
        assert row["env.stiffness"] == run.point["env.stiffness"]
        assert row["controller"] == run.controller and row["seed"] == run.seed == 1
        statuses[row["status"]] = statuses.get(row["status"], 0) + 1
        try:
            alone = run_scenario("fr5-experiment", run.controller, None, run.overrides)
        except Fr5AdmittanceError as error:  # refused alone: the row says the same
            assert row["status"] in ("rejected", "unstable")
            assert row["error"] == str(error)
            assert row["peak_N"] is None and row["ticks"] is None
            continue
        assert row["error"] is None and row["wall_s"] > 0 and row["version"]
        for key in SUMMARY_KEYS:
            if key not in ("ik_median_us", "ik_p99_us", "ticks_per_s"):
                assert row[key] == alone[key], key
    # stiff contact: the stability check refuses; a window longer than the path: refused
    assert statuses == {"completed": 2, "rejected": 2, "unstable": 4}


@pytest.mark.slow  # two MuJoCo runs with the payload identified, one in a new process
def test_a_mujoco_sweep_row_equals_polish_json(client, tmp_path):
    spec = _arm_spec({"env.stiffness": [6000.0]}, controllers=("TD+AAC",), plant="mujoco")
    report = run_sweep(spec, tmp_path / "s", client=client, progress=False, say=lambda _: None)
    assert report.done == 1
    (run,) = plan_runs(spec)
    (row,) = [decode(r) for r in read_results(tmp_path / "s").to_pylist()]
    assert row["plant"] == "mujoco"
    sets = [f"--set={key}={value}" for key, value in run.overrides.items()]
    argv = ["polish", "--scenario", "fr5-experiment", "--controller", run.controller, *sets]
    polish = subprocess.run(
        [sys.executable, "-m", "fr5_admittance", *argv, "--json", "--out", str(tmp_path / "p")],
        env=dict(os.environ, PYTHONPATH=str(ROOT / "src")),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert polish.returncode == 0, polish.stderr
    alone = json.loads(polish.stdout)
    assert row["status"] == "completed" and row["error"] is None
    assert row["plant_info"]["plant"] == "mujoco" and row["payload"]["source"] == "identified"
    assert row["peak_true_N"] is not None  # the MuJoCo plant knows the true contact force
    for key in SUMMARY_KEYS:
        if key not in ("ik_median_us", "ik_p99_us", "ticks_per_s"):
            assert row[key] == alone[key], key


def test_an_interrupted_sweep_resumes_to_the_same_table(client, tmp_path):
    spec = _arm_spec({"env.stiffness": [4000.0, 8000.0]})
    quiet = {"client": client, "progress": False, "say": lambda _: None}
    # the uninterrupted sweep on a local cluster of its own (what the command line starts)
    whole = run_sweep(spec, tmp_path / "whole", workers=2, progress=False, say=lambda _: None)
    assert whole.done == 4 and whole.workers == 2

    seen = []

    def stop(rows):
        seen.extend(rows)
        if len(seen) >= 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt, match="--resume"):
        run_sweep(spec, tmp_path / "part", on_rows=stop, **quiet)
    partial = read_results(tmp_path / "part")
    assert 2 <= partial.num_rows < 4  # what finished is saved, the rest is not
    assert (tmp_path / "part" / "results.parquet").is_file()
    with pytest.raises(Fr5AdmittanceError, match="--resume"):
        run_sweep(spec, tmp_path / "part", **quiet)  # never overwritten by accident
    report = run_sweep(spec, tmp_path / "part", resume=True, **quiet)
    assert report.skipped == partial.num_rows and report.done == 4 - partial.num_rows
    assert _rows(tmp_path / "part") == _rows(tmp_path / "whole")
    again = run_sweep(spec, tmp_path / "part", resume=True, **quiet)
    assert again.done == 0 and again.skipped == 4
    assert not (tmp_path / "part" / "parts").exists()  # merged and tidied


def test_a_killed_worker_loses_no_run(tmp_path):
    spec = _arm_spec({"env.stiffness": [4000.0, 6000.0]})
    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0"
    )
    killed = []
    with Client(cluster) as client:

        def kill_one(rows):
            if killed:
                return
            busy = [w for w, keys in client.processing().items() if keys]
            pids = client.run(os.getpid)
            victim = busy[0] if busy else next(iter(pids))
            killed.append((victim, client.processing()[victim]))
            os.kill(pids[victim], signal.SIGKILL)

        report = run_sweep(
            spec,
            tmp_path / "k",
            client=client,
            on_rows=kill_one,
            progress=False,
            say=lambda _: None,
        )
    cluster.close()
    assert killed and killed[0][1], "a worker was killed while it ran a task"
    rows = read_results(tmp_path / "k").to_pylist()
    assert report.done == len(rows) == 4
    assert {r["status"] for r in rows} == {"completed"}  # the lost task ran again elsewhere
    assert sorted(r["run_index"] for r in rows) == list(range(4))


def _cli(args, **kwargs):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    command = [sys.executable, "-m", "fr5_admittance", "sweep", *args]
    return subprocess.Popen(
        command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs
    )


def test_the_command_line_sweeps_a_1d_map_on_a_cluster_by_its_address_and_draws_it(
    client, tmp_path, capsys
):
    from fr5_admittance.cli import main

    spec = tmp_path / "p.toml"
    spec.write_text(
        'base = "paper"\ncontrollers = ["AAC"]\nallow_unstable = true\n'
        '[set]\n"sim.duration" = 1.0\n"sim.steady_window" = 0.5\n'
        '[axes]\n"sim.dt" = {log = [1e-3, 2e-2], n = 3}\n'
        '"controller.sigma" = {log = [1e-3, 1.0], n = 3}\n'
    )
    out = tmp_path / "s"
    address = client.scheduler.address
    assert main(["sweep", str(spec), "--scheduler", address, "--out", str(out), "--json"]) == 0
    captured = capsys.readouterr()
    stdout, stderr = captured.out, captured.err
    report = json.loads(stdout)
    assert report["runs"] == report["done"] == 9 and report["workers"] == 2
    assert client.run(os.getpid)  # the cluster is still up: a sweep closes only its own
    # sigma >= dt*b/m is refused; at 20 ms the admittance loop itself runs away
    assert report["statuses"] == {"completed": 4, "diverged": 3, "rejected": 2}
    assert {Path(p).name for p in report["maps"]} == {
        "status.png",
        "overshoot_N.png",
        "steady_state_band_N.png",
        "rms_N.png",
    }
    assert "9 runs" in stderr and "about" in stderr  # the count and the estimate come first
    argv = ["sweep", "--plot", str(out), "--x", "controller.sigma", "--y", "sim.dt"]
    assert main([*argv, "--metric", "settling_time_s"]) == 0
    assert Path(capsys.readouterr().out.strip()).is_file()
    assert main([*argv, "--metric", "rms"]) == 2
    assert "did you mean 'rms_N'?" in capsys.readouterr().err
    figure = tmp_path / "docs" / "band.png"  # one map to a chosen file, the first two axes
    plot = ["sweep", "--plot", str(out), "--metric", "steady_state_band_N"]
    assert main([*plot, "--figure", str(figure)]) == 0
    assert capsys.readouterr().out.strip() == str(figure) and figure.stat().st_size > 0
    assert main(["sweep", "--plot", str(out), "--figure", str(figure)]) == 2
    assert "give its --metric" in capsys.readouterr().err


@pytest.mark.slow  # two command-line sweeps, each starting its own local cluster
def test_ctrl_c_on_the_command_line_keeps_the_finished_rows_and_resume_does_the_rest(tmp_path):
    spec = tmp_path / "slow.toml"
    spec.write_text(  # 6 tasks (one per period) of two 100k-tick runs, about 0.5 s each
        'base = "paper"\ncontrollers = ["AAC"]\n[set]\n"sim.duration" = 10.0\n'
        '"sim.steady_window" = 1.0\n[axes]\n"sim.dt" = {lin = [1e-4, 1.5e-4], n = 6}\n'
        '"controller.sigma" = [0.001, 0.002]\n'
    )
    out = tmp_path / "slow"
    args = [str(spec), "--workers", "1", "--out", str(out), "--engine", "scalar", "--no-maps"]
    process = _cli(args)
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and not list((out / "parts").glob("*.parquet")):
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "--resume" in err.splitlines()[-1]
    saved = read_results(out).num_rows
    assert 2 <= saved < 12
    resumed = _cli([*args, "--resume", "--json"])
    stdout, stderr = resumed.communicate(timeout=120)
    assert resumed.returncode == 0, stderr
    assert json.loads(stdout)["skipped"] == saved
    assert read_results(out).num_rows == 12


@pytest.mark.parametrize(
    ("seconds", "text"),
    [
        (0.5, "0.5 s"),
        (9.0, "9 s"),
        (42.4, "42 s"),
        (100.0, "100 s"),
        (119.0, "119 s"),
        (150.0, "2.5 min"),
        (7300.0, "2.03 h"),
    ],
)
def test_the_progress_line_writes_durations_a_reader_reads(seconds, text):
    from fr5_admittance.sim.resources import human_seconds

    assert human_seconds(seconds) == text  # 100 s was "1e+02 s"
