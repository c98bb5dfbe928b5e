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
