"""The historian's store on its own: retention, held values across devices, decimation."""

from __future__ import annotations

import asyncio

from hmi_web.historian import Historian


def test_retention_drops_old_samples_and_memory_holds_the_recent_ones(tmp_path):
    historian = Historian(tmp_path / "h.sqlite", retention_h=1.0, memory_s=10.0)
    # WAL: the trend queries of the page read while the poller writes
    assert historian.db.execute("PRAGMA journal_mode").fetchone() == ("wal",)
    hour = 3_600_000
    for t in range(0, 20_000, 1000):
        historian.record(t, [("X", float(t))])
    asyncio.run(historian.flush(now_ms=20_000))
    assert [t for t, _ in historian.memory["X"]] == list(range(9000, 20_000, 1000))
    assert asyncio.run(historian.query(["X"], 0, 20_000))["t"] == list(
        range(0, 20_000, 1000)
    )  # SQLite + memory
    historian.record(hour + 5000, [("X", 1.0)])
    asyncio.run(historian.flush(now_ms=hour + 5000))
    older = historian.db.execute("SELECT t FROM samples ORDER BY t").fetchall()
    assert [t for (t,) in older] == [*range(5000, 20_000, 1000), hour + 5000]


def test_tags_of_two_devices_share_one_time_axis_holding_values(tmp_path):
    historian = Historian(tmp_path / "h.sqlite", retention_h=1.0, memory_s=60.0)
    historian.record(100, [("A", 1.0)])
    historian.record(150, [("B", 10.0)])
    historian.record(200, [("A", None)])  # not good at that poll
    historian.record(250, [("B", 20.0)])
    result = asyncio.run(historian.query(["A", "B"], 0, 1000))
    assert result == {
        "t": [100, 150, 200, 250],
        "series": {"A": [1.0, 1.0, None, None], "B": [None, 10.0, 10.0, 20.0]},
    }


def test_decimation_keeps_the_peaks(tmp_path):
    historian = Historian(tmp_path / "h.sqlite", retention_h=1.0, memory_s=60.0)
    for i in range(1000):
        historian.record(i, [("A", 100.0 if i == 537 else -50.0 if i == 222 else 0.0)])
    result = asyncio.run(historian.query(["A"], 0, 1000, max_points=20))
    assert len(result["t"]) <= 20 and 537 in result["t"] and 222 in result["t"]
    assert max(result["series"]["A"]) == 100.0 and min(result["series"]["A"]) == -50.0
