"""The tick log: rows appended as tuples reach the arrays, in order, whenever they are read."""

from __future__ import annotations

import numpy as np
import pytest

from fr5_admittance.errors import Fr5AdmittanceError
from fr5_admittance.sim.log import FLUSH_TICKS, TickLog, load_log

CHANNELS = {"t": ((), "s"), "p": ((3,), "m"), "flag": ((), "")}


def _row(k: int) -> tuple:
    return (0.001 * k, np.array([k, 2.0 * k, 3.0 * k]), k % 2)


def test_appended_rows_are_read_back_in_order_across_flushes():
    ticks = 2 * FLUSH_TICKS + 7  # two automatic flushes and a partial block
    log = TickLog(ticks + 5, CHANNELS)
    for k in range(ticks):
        log.append(_row(k))
    assert log.count == ticks
    view = log.view()
    k = np.arange(ticks)
    np.testing.assert_array_equal(view["t"], 0.001 * k)
    np.testing.assert_array_equal(view["p"], np.stack((k, 2.0 * k, 3.0 * k), axis=1))
    np.testing.assert_array_equal(view["flag"], k % 2)
    assert np.all(np.isnan(log.arrays["t"][ticks:]))  # reserved, never written


def test_reading_a_channel_brings_it_up_to_date_every_tick():
    log = TickLog(10, CHANNELS)
    for k in range(10):
        log.append(_row(k))
        assert log.arrays["t"][k] == 0.001 * k  # what a live view reads after each tick
        np.testing.assert_array_equal(log.arrays["p"][k], [k, 2.0 * k, 3.0 * k])


def test_a_row_keeps_its_values_when_the_caller_reuses_names():
    log = TickLog(3, {"p": ((3,), "m")})
    p = np.zeros(3)
    for _ in range(3):
        p = p + 1.0  # a new array each tick, as the loop makes them
        log.append((p,))
    np.testing.assert_array_equal(log.view()["p"][:, 0], [1.0, 2.0, 3.0])


def test_a_value_repeated_on_every_row_is_stored_on_every_row():
    # the same objects every tick (a stack that does not estimate logs one NaN record), equal
    # values in distinct objects, and a same-object start and end with other rows between
    nan, axis, p = float("nan"), (0.0, 0.0, -1.0), np.array([1.0, 2.0, 3.0])
    channels = {"a": ((), ""), "b": ((3,), ""), "c": ((3,), "m"), "d": ((), ""), "e": ((3,), "")}
    ticks = FLUSH_TICKS + 5
    log = TickLog(ticks, channels)
    for k in range(ticks):
        edge = k % FLUSH_TICKS in (0, FLUSH_TICKS - 1) or k == ticks - 1  # of its block
        middle = 5.0 if edge else 7.0
        log.append((nan, axis, p, middle, [0.0, 1.0, 2.0]))
    view = log.view()
    assert np.isnan(view["a"]).all()
    np.testing.assert_array_equal(view["b"], np.tile(axis, (ticks, 1)))
    np.testing.assert_array_equal(view["c"], np.tile(p, (ticks, 1)))
    middle = np.full(ticks, 7.0)
    middle[[0, FLUSH_TICKS - 1, FLUSH_TICKS, ticks - 1]] = 5.0  # each block's first and last
    np.testing.assert_array_equal(view["d"], middle)
    np.testing.assert_array_equal(view["e"], np.tile([0.0, 1.0, 2.0], (ticks, 1)))


def test_a_value_that_is_not_a_number_is_numpys_error_even_on_every_row():
    log = TickLog(3, {"a": ((), "")})
    for _ in range(3):
        log.append(("fast",))
    with pytest.raises(ValueError, match="fast"):
        log.flush()


def test_full_log_and_wrong_rows_raise_clear_errors():
    log = TickLog(1, CHANNELS)
    with pytest.raises(Fr5AdmittanceError, match="3 channels"):
        log.append((0.0, np.zeros(3)))
    log.append(_row(0))
    with pytest.raises(Fr5AdmittanceError, match="full"):
        log.append(_row(1))
    assert log.count == 1


def test_save_writes_the_appended_rows(tmp_path):
    log = TickLog(FLUSH_TICKS + 3, CHANNELS)
    for k in range(FLUSH_TICKS + 3):
        log.append(_row(k))
    log.meta["status"] = "completed"
    npz, csv = log.save(tmp_path / "log")
    channels, meta = load_log(npz)
    assert meta["ticks"] == FLUSH_TICKS + 3 and meta["status"] == "completed"
    np.testing.assert_array_equal(channels["p"][-1], _row(FLUSH_TICKS + 2)[1])
    lines = csv.read_text().splitlines()
    assert lines[0] == "t [s],p_0 [m],p_1 [m],p_2 [m],flag"
    assert len(lines) == FLUSH_TICKS + 4


def _filled(ticks: int, **options) -> TickLog:
    log = TickLog(ticks, CHANNELS, **options)
    for k in range(ticks):
        log.append(_row(k))
    return log


def test_a_spooled_log_saves_the_same_file_as_one_in_memory(tmp_path, monkeypatch):
    monkeypatch.setattr("fr5_admittance.sim.log.CHUNK_TICKS", 2 * FLUSH_TICKS)
    ticks = 5 * FLUSH_TICKS + 11  # two full chunks spilled, a partial one in memory
    memory = _filled(ticks)
    spooled = _filled(ticks, memory_ticks=FLUSH_TICKS, spool_dir=tmp_path / "spool")
    assert spooled.spooled and not memory.spooled
    assert sorted(p.name for p in (tmp_path / "spool").iterdir()) == ["flag.raw", "p.raw", "t.raw"]
    with pytest.raises(Fr5AdmittanceError, match="blocks"):
        spooled.view()
    a, _ = load_log(memory.save(tmp_path / "a")[0])
    b, _ = load_log(spooled.save(tmp_path / "b")[0])
    assert (tmp_path / "a.csv").read_text() == (tmp_path / "b.csv").read_text()
    for name in CHANNELS:
        np.testing.assert_array_equal(a[name], b[name])
    spooled.close()
    assert not (tmp_path / "spool").exists()


def test_a_long_log_without_a_spool_folder_is_refused():
    with pytest.raises(Fr5AdmittanceError, match="spool"):
        TickLog(100, CHANNELS, memory_ticks=10)


def test_every_keeps_one_tick_in_n_and_the_blocks_see_every_tick():
    seen: list[float] = []
    log = _filled(1000, every=7, on_block=lambda block: seen.extend(block["t"].tolist()))
    log.flush()
    assert log.ticks == 1000 and log.count == len(range(0, 1000, 7))
    np.testing.assert_array_equal(log.view()["t"], 0.001 * np.arange(0, 1000, 7))
    assert seen == [0.001 * k for k in range(1000)]


def test_sampled_strides_a_long_log_for_plots(tmp_path):
    log = _filled(3 * FLUSH_TICKS, memory_ticks=FLUSH_TICKS, spool_dir=tmp_path / "s")
    sampled = log.sampled(100)
    stride = -(-3 * FLUSH_TICKS // 100)
    np.testing.assert_array_equal(sampled["t"], 0.001 * np.arange(0, 3 * FLUSH_TICKS, stride))
    log.close()


def test_saved_files_share_the_mode_of_any_other_file(tmp_path):
    log = _filled(10)
    npz, csv = log.save(tmp_path / "log")
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    modes = {p.stat().st_mode & 0o777 for p in (npz, csv, plain)}
    assert len(modes) == 1


@pytest.mark.parametrize(
    "damage",
    [
        lambda data: data[: len(data) // 2],  # truncated
        lambda data: b"PK\x03\x04" + b"\x00" * 64,  # a zip header and nothing
        lambda data: data[:100] + bytes(200) + data[300:],  # bytes overwritten
        lambda data: b"",  # empty
    ],
)
def test_a_damaged_log_is_a_clear_error_naming_the_path(tmp_path, damage):
    npz, _ = _filled(2 * FLUSH_TICKS).save(tmp_path / "log")
    broken = tmp_path / "broken.npz"
    broken.write_bytes(damage(npz.read_bytes()))
    with pytest.raises(Fr5AdmittanceError, match="broken.npz"):
        load_log(broken)
