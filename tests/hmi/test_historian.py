"""The historian's store on its own, on SQLite and on PostgreSQL: retention, held values across
devices, decimation in memory and in SQL; then what only PostgreSQL does (1 s aggregates, a server
that drops the connection) and how the configuration chooses it."""

from __future__ import annotations

import asyncio
from dataclasses import replace

import pytest

from hmi_web.config import Config, HmiConfigError, load_config
from hmi_web.historian import HistorianError, SqliteStore, open_historian
from tests.hmi.pg_cluster import free_port

HOUR = 3_600_000
PG_KEYS = {"partition_h": 1.0, "aggregate_days": 0.0}  # SQLite has neither; PostgreSQL: hour partitions


def test_retention_drops_old_samples_and_memory_holds_the_recent_ones(make_historian):
    historian = make_historian(retention_h=1.0, memory_s=10.0, **PG_KEYS)
    for t in range(0, 20_000, 1000):
        historian.record(t, [("X", float(t))])
    asyncio.run(historian.flush(now_ms=20_000))
    assert [t for t, _ in historian.memory["X"]] == list(range(9000, 20_000, 1000))
    # the store (before 9 s) + memory
    assert asyncio.run(historian.query(["X"], 0, 20_000))["t"] == list(range(0, 20_000, 1000))
    historian.record(3 * HOUR + 5000, [("X", 1.0)])
    asyncio.run(historian.flush(now_ms=3 * HOUR + 5000))
    historian.memory.clear()  # what the store kept, alone
    assert asyncio.run(historian.query(["X"], 0, 3 * HOUR + 5000)) == {
        "t": [3 * HOUR + 5000],
        "series": {"X": [1.0]},
    }


def test_sqlite_is_written_in_wal_mode(tmp_path):
    # WAL: the trend queries of the page read while the poller writes
    store = SqliteStore(tmp_path / "h.sqlite", retention_h=1.0)
    assert store.db.execute("PRAGMA journal_mode").fetchone() == ("wal",)


def test_tags_of_two_devices_share_one_time_axis_holding_values(make_historian):
    historian = make_historian(retention_h=1.0, memory_s=60.0)
    historian.record(100, [("A", 1.0)])
    historian.record(150, [("B", 10.0)])
    historian.record(200, [("A", None)])  # not good at that poll
    historian.record(250, [("B", 20.0)])
    expected = {
        "t": [100, 150, 200, 250],
        "series": {"A": [1.0, 1.0, None, None], "B": [None, 10.0, 10.0, 20.0]},
    }
    assert asyncio.run(historian.query(["A", "B"], 0, 1000)) == expected
    asyncio.run(historian.flush(now_ms=1000))
    historian.memory.clear()
    assert asyncio.run(historian.query(["A", "B"], 0, 1000)) == expected  # the same from the store


@pytest.mark.parametrize("memory_s", [60.0, 0.0], ids=["memory", "store"])
def test_decimation_keeps_the_peaks(make_historian, memory_s):
    historian = make_historian(retention_h=1.0, memory_s=memory_s)
    for i in range(1000):
        historian.record(i, [("A", 100.0 if i == 537 else -50.0 if i == 222 else 0.0)])
    asyncio.run(historian.flush(now_ms=1000))
    result = asyncio.run(historian.query(["A"], 0, 1000, max_points=20))
    assert len(result["t"]) <= 20 and 537 in result["t"] and 222 in result["t"]
    assert max(result["series"]["A"]) == 100.0 and min(result["series"]["A"]) == -50.0
    # the database sends each bucket's extremes, not the 1000 samples
    assert len(historian.store.older("A", 0, 1001, bucket_ms=100)) <= 20


@pytest.fixture
def pg(pg_cluster):
    """A PostgreSQL historian's configuration on a database of its own."""
    url = pg_cluster.url(pg_cluster.new_database())
    return Config(historian_url=url, historian_password_file=pg_cluster.password_file, partition_h=1.0)


def test_old_raw_samples_are_kept_as_1_s_aggregates(pg, tmp_path):
    historian = open_historian(replace(pg, retention_h=2.0, aggregate_days=1.0), tmp_path)
    for t in range(0, 10_000, 100):
        historian.record(t, [("X", float(t // 1000 * 10 + t % 1000 // 100))])  # second s: 10 s .. 10 s + 9
    asyncio.run(historian.flush(now_ms=10_000))
    historian.record(4 * HOUR, [("X", 0.0)])
    asyncio.run(historian.flush(now_ms=4 * HOUR))  # the raw partition of hour 0 is dropped
    historian.memory.clear()
    result = asyncio.run(historian.query(["X"], 0, 4 * HOUR))
    assert result["t"] == [*range(0, 10_000, 1000), 4 * HOUR]
    assert result["series"]["X"] == [10 * s + 4.5 for s in range(10)] + [0.0]  # each second's mean
    peaks = asyncio.run(historian.query(["X"], 0, 9999, max_points=2))
    assert set(peaks["series"]["X"]) == {0.0, 99.0}  # decimated: the seconds' least minimum, greatest maximum
    historian.close()


def test_samples_stay_pending_while_the_server_drops_the_connection(pg, pg_cluster, tmp_path):
    historian = open_historian(pg, tmp_path)
    historian.record(1000, [("X", 1.0)])
    asyncio.run(historian.flush(now_ms=1000))
    historian.record(2000, [("X", 2.0)])
    database = pg.historian_url.rsplit("/", 1)[1]
    with pg_cluster.admin() as admin:
        admin.execute(
            "SELECT pg_terminate_backend(pid) FROM pg_stat_activity WHERE datname = %s", (database,)
        )
    with pytest.raises(Exception, match="terminat|closed|connection"):
        asyncio.run(historian.flush(now_ms=2000))
    asyncio.run(historian.flush(now_ms=3000))  # a new connection writes what was pending
    historian.memory.clear()
    assert asyncio.run(historian.query(["X"], 0, 3000)) == {"t": [1000, 2000], "series": {"X": [1.0, 2.0]}}
    historian.close()


def test_a_wrong_password_or_no_server_is_one_sentence(pg, tmp_path):
    wrong = tmp_path / "wrong"
    wrong.write_text("not-the-password\n", encoding="utf-8")
    with pytest.raises(
        HistorianError, match=r"^historian: cannot connect to postgresql://plclab@127\.0\.0\.1:\d+/h_"
    ):
        open_historian(replace(pg, historian_password_file=wrong), tmp_path)
    nowhere = f"postgresql://plclab@127.0.0.1:{free_port()}/x"
    with pytest.raises(HistorianError, match="cannot connect to " + nowhere):
        open_historian(Config(historian_url=nowhere), tmp_path)
    with pytest.raises(HistorianError, match=f"cannot read the password file {tmp_path / 'none'}"):
        open_historian(Config(historian_url=nowhere, historian_password_file=tmp_path / "none"), tmp_path)


def test_the_url_chooses_postgresql_and_never_holds_a_password(tmp_path):
    config_file = tmp_path / "hmi.toml"
    config_file.write_text('[historian]\nurl = "postgresql://hmi@db:5432/lab"\npassword_file = "pw"\n')
    config = load_config(config_file)
    assert (config.historian_url, config.historian_password_file) == (
        "postgresql://hmi@db:5432/lab",
        tmp_path / "pw",
    )
    assert load_config().historian_url == ""  # the shipped file: SQLite
    for url, says in [
        ("postgresql://hmi:secret@db/lab", "url must not hold a password"),
        ("postgresql://db/lab?password=secret", "url must not hold a password"),
        ("mysql://db/lab", "url must be postgresql://"),
    ]:
        config_file.write_text(f'[historian]\nurl = "{url}"\n')
        with pytest.raises(HmiConfigError, match=f"hmi.toml: \\[historian\\]: {says}"):
            load_config(config_file)


def test_a_long_trend_is_read_from_the_stored_extremes_and_keeps_every_peak(tmp_path):
    """Buckets of 10 s or more are answered from each 5 s span's extremes (kept as samples are
    written, over several flushes), with the partial spans at the window's ends read from the
    samples; a store made before the extremes table gets it filled from its samples."""
    import sqlite3

    from hmi_web.historian import Historian

    path = tmp_path / "h.sqlite"
    peaks = {123_400: 90.0, 777_700: -70.0, 1_199_900: 55.0, 100: -66.0}  # the last near the start
    samples = [(t, peaks.get(t, float(t % 1000) / 100.0)) for t in range(0, 1_200_000, 100)]
    samples[5000] = (samples[5000][0], None)  # a sample that was not good
    store = SqliteStore(path, retention_h=24.0)
    for n in range(0, len(samples), 777):  # flushes that split 5 s spans
        store.write([("A", t, v) for t, v in samples[n : n + 777]], samples[-1][0])
    store.close()
    want = sorted(peaks)
    for fresh in (False, True):
        if fresh:  # the same samples in a store from before the extremes table
            db = sqlite3.connect(path)
            db.execute("DROP TABLE extremes")
            db.commit()
            db.close()
        historian = Historian(SqliteStore(path, retention_h=24.0), memory_s=0.0)
        rows = historian.store.older("A", 30, 1_200_000, bucket_ms=20_000)
        assert len(rows) <= 2 * (1_200_000 // 20_000 + 2)
        assert [t for t, v in rows if v in peaks.values()] == want
        result = asyncio.run(historian.query(["A"], 30, 1_199_999, max_points=120))
        assert [t for t in want if t in result["t"]] == want
        historian.close()
