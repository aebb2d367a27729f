"""The historian: every trended tag at full poll rate, recent samples in memory, all of them in a store.

Samples are appended in memory on the event loop (cheap) and written to the store by `flush`, which
the app runs about once a second on a worker thread, so a slow disk or database never delays a poll.
Range queries read memory for the window it holds and the store for what is older. The store is
SQLite in the data directory (the embedded default) or PostgreSQL (`[historian] url`,
hmi_web/historian_pg.py); both answer the same `Store` calls, and both decimate in SQL.
"""

from __future__ import annotations

import asyncio
import bisect
import sqlite3
import threading
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

from hmi_web.config import Config
from hmi_web.store import open_db

SCHEMA = """
CREATE TABLE IF NOT EXISTS tags (id INTEGER PRIMARY KEY, name TEXT UNIQUE NOT NULL);
CREATE TABLE IF NOT EXISTS samples (
    tag INTEGER NOT NULL, t INTEGER NOT NULL, v REAL, PRIMARY KEY (tag, t)
) WITHOUT ROWID;
"""
# Per tag and EXTREMES_MS of time from b, the samples with the least and the greatest value (the
# first sample, value null, while the span has no good value): a trend of 24 h reads 17,280 of
# these per tag instead of 864,000 samples at 10 Hz.
EXTREMES = """
CREATE TABLE IF NOT EXISTS extremes (
    tag INTEGER NOT NULL, b INTEGER NOT NULL, tmin INTEGER NOT NULL, vmin REAL,
    tmax INTEGER NOT NULL, vmax REAL, PRIMARY KEY (tag, b)
) WITHOUT ROWID;
"""
EXTREMES_MS = 5_000
# A span's extremes merged with those already stored (the span's samples come in several flushes).
MERGE_EXTREMES = """
INSERT INTO extremes (tag, b, tmin, vmin, tmax, vmax) VALUES (?, ?, ?, ?, ?, ?)
ON CONFLICT (tag, b) DO UPDATE SET
    tmin = CASE WHEN excluded.vmin < vmin OR (vmin IS NULL AND excluded.vmin IS NOT NULL)
        THEN excluded.tmin ELSE tmin END,
    vmin = CASE WHEN excluded.vmin < vmin OR vmin IS NULL THEN coalesce(excluded.vmin, vmin) ELSE vmin END,
    tmax = CASE WHEN excluded.vmax > vmax OR (vmax IS NULL AND excluded.vmax IS NOT NULL)
        THEN excluded.tmax ELSE tmax END,
    vmax = CASE WHEN excluded.vmax > vmax OR vmax IS NULL THEN coalesce(excluded.vmax, vmax) ELSE vmax END
"""
# The extremes of a store made before the table: once, when the table is new.
FILL_EXTREMES = f"""
INSERT OR IGNORE INTO extremes (tag, b, tmin, vmin, tmax, vmax)
SELECT lo.tag, lo.b, lo.t, lo.v, hi.t, hi.v FROM
    (SELECT tag, t - t % {EXTREMES_MS} AS b, t, min(v) AS v FROM samples GROUP BY tag, b) AS lo
    JOIN (SELECT tag, t - t % {EXTREMES_MS} AS b, t, max(v) AS v FROM samples GROUP BY tag, b) AS hi
    ON lo.tag = hi.tag AND lo.b = hi.b
"""
# Decimated from the extremes: each bucket's least minimum and greatest maximum, at their samples'
# times. Parameters: tag, first span, end of the spans, start, bucket width, twice.
DECIMATED_EXTREMES = """
SELECT t, v FROM (
    SELECT tmin AS t, min(vmin) AS v FROM extremes WHERE tag = ? AND b >= ? AND b < ? GROUP BY (b - ?) / ?
    UNION SELECT tmax AS t, max(vmax) AS v FROM extremes WHERE tag = ? AND b >= ? AND b < ?
    GROUP BY (b - ?) / ?
) ORDER BY t
"""
Sample = tuple[int, float | None]
Pending = list[tuple[str, int, float | None]]
PRUNE_PERIOD_MS = 60_000
SQLITE_RETENTION_H = 24.0  # without [historian] retention_h
# Samples kept for the next flush while the store cannot be written (a database restarting): at 10 Hz
# and 200 tags, about 8 minutes. Beyond it the oldest are dropped, and the log says so.
MAX_PENDING = 1_000_000

# Per time bucket of [start, end), the sample with the least and the one with the greatest value
# (a null sample for a bucket without a good value): what a trend pen needs to show the peaks,
# answered by the database instead of shipping every sample. SQLite gives a bare column the row
# of the min() or max() beside it (sqlite.org/lang_select.html, "bare columns"): one pass each.
# Parameters: tag, start, stop, start, bucket width (ms), twice.
DECIMATED = """
SELECT t, v FROM (
    SELECT t, min(v) AS v FROM samples WHERE tag = ? AND t >= ? AND t < ? GROUP BY (t - ?) / ?
    UNION SELECT t, max(v) AS v FROM samples WHERE tag = ? AND t >= ? AND t < ? GROUP BY (t - ?) / ?
) ORDER BY t
"""


class HistorianError(RuntimeError):
    """The store cannot be opened (no such database, refused credentials); one sentence naming it."""


class Store(Protocol):
    """Where samples older than the memory window live."""

    def write(self, pending: Pending, now_ms: int) -> None:
        """Append the samples and apply retention; called on a worker thread, one call at a time."""

    def older(self, name: str, start: int, stop: int, bucket_ms: int | None) -> list[Sample]:
        """The tag's samples with start <= t < stop, oldest first; with bucket_ms, only each bucket's
        (from start) least and greatest. Called on worker threads, maybe while `write` runs."""

    def close(self) -> None: ...


class SqliteStore:
    """The embedded store: one SQLite file (WAL), samples keyed (tag, t), pruned per tag."""

    def __init__(self, path: Path, retention_h: float) -> None:
        self.db: sqlite3.Connection = open_db(path, SCHEMA)
        if not self.db.execute("SELECT 1 FROM sqlite_master WHERE name = 'extremes'").fetchone():
            self.db.executescript(f"BEGIN; {EXTREMES}; {FILL_EXTREMES}; COMMIT;")
        self.retention_ms = int(retention_h * 3600_000)
        self._ids: dict[str, int] = dict(
            (name, i) for i, name in self.db.execute("SELECT id, name FROM tags").fetchall()
        )
        self._lock = threading.Lock()
        self._pruned_ms = 0

    def write(self, pending: Pending, now_ms: int) -> None:
        with self._lock:
            self.db.execute("BEGIN")
            for name in {name for name, _, _ in pending} - self._ids.keys():
                self._id(name)
            ids = self._ids
            # in key order: each insert lands next to the one before in the (tag, t) B-tree
            rows = sorted((ids[name], t, v) for name, t, v in pending)
            self.db.executemany("INSERT OR REPLACE INTO samples (tag, t, v) VALUES (?, ?, ?)", rows)
            self.db.executemany(MERGE_EXTREMES, extremes(rows))
            if now_ms - self._pruned_ms >= PRUNE_PERIOD_MS:
                # Per tag, so SQLite walks the (tag, t) key instead of scanning every sample.
                cutoff = now_ms - self.retention_ms
                tags = [(i, cutoff) for i in self._ids.values()]
                self.db.executemany("DELETE FROM samples WHERE tag = ? AND t < ?", tags)
                spans = [(i, cutoff - EXTREMES_MS) for i in self._ids.values()]
                self.db.executemany("DELETE FROM extremes WHERE tag = ? AND b <= ?", spans)
                self._pruned_ms = now_ms
            self.db.execute("COMMIT")

    def _id(self, name: str) -> int:
        if name not in self._ids:
            cursor = self.db.execute("INSERT OR IGNORE INTO tags (name) VALUES (?)", (name,))
            self._ids[name] = (
                cursor.lastrowid
                or self.db.execute("SELECT id FROM tags WHERE name = ?", (name,)).fetchone()[0]
            )
        return self._ids[name]

    def older(self, name: str, start: int, stop: int, bucket_ms: int | None) -> list[Sample]:
        if name not in self._ids:
            return []
        tag = self._ids[name]
        with self._lock:
            if bucket_ms is None:
                sql = "SELECT t, v FROM samples WHERE tag = ? AND t >= ? AND t < ? ORDER BY t"
                return self.db.execute(sql, (tag, start, stop)).fetchall()
            if bucket_ms < 2 * EXTREMES_MS:
                return self._decimated(tag, start, stop, start, bucket_ms)
            # whole spans from their extremes, the partial ones at either end from their samples
            lo = -(-start // EXTREMES_MS) * EXTREMES_MS
            hi = max(lo, stop // EXTREMES_MS * EXTREMES_MS)
            spans = (tag, lo, hi, start, bucket_ms)
            middle = self.db.execute(DECIMATED_EXTREMES, spans + spans).fetchall()
            head = self._decimated(tag, start, min(lo, stop), start, bucket_ms)
            return head + middle + self._decimated(tag, hi, stop, start, bucket_ms)

    def _decimated(self, tag: int, start: int, stop: int, origin: int, bucket_ms: int) -> list[Sample]:
        """Each bucket's (from origin) least and greatest sample in start <= t < stop."""
        if start >= stop:
            return []
        window = (tag, start, stop, origin, bucket_ms)
        return self.db.execute(DECIMATED, window + window).fetchall()

    def close(self) -> None:
        self.db.close()


class Historian:
    def __init__(self, store: Store, memory_s: float) -> None:
        self.store = store
        self.memory_ms = int(memory_s * 1000)
        self.memory: dict[str, deque[Sample]] = {}
        self._pending: Pending = []

    def record(self, t_ms: int, values: Sequence[tuple[str, float | None]]) -> None:
        """One poll's values of trended tags (None for a value that is not good)."""
        for name, value in values:
            ring = self.memory.setdefault(name, deque())
            ring.append((t_ms, value))
            while ring and ring[0][0] < t_ms - self.memory_ms:
                ring.popleft()
            self._pending.append((name, t_ms, value))

    async def flush(self, now_ms: int) -> None:
        """Write pending samples and apply retention, on a worker thread. When the store fails the
        samples stay pending (at most MAX_PENDING, the oldest dropped) for the next flush."""
        pending, self._pending = self._pending, []
        try:
            await asyncio.to_thread(self.store.write, pending, now_ms)
        except BaseException:
            self._pending = (pending + self._pending)[-MAX_PENDING:]
            raise

    async def query(self, names: Sequence[str], start: int, end: int, max_points: int | None = None) -> dict:
        """{"t": [...], "series": {name: [...]}} on the union of the tags' sample times.

        Tags of different devices are polled at different instants: at a time where a tag has no
        sample of its own it holds its previous one, as a trend pen does. The memory rings are
        copied here, on the loop that appends to them; the store is read on a worker thread, already
        decimated (each bucket's extremes) when max_points is given."""
        rings = {name: list(self.memory.get(name, ())) for name in names}
        bucket_ms = -(-(end + 1 - start) // max(1, max_points // 2)) if max_points else None
        per_tag = await asyncio.to_thread(self._samples, rings, start, end, bucket_ms)
        times = sorted({t for samples in per_tag.values() for t, _ in samples})
        series = {name: _held(samples, times) for name, samples in per_tag.items()}
        if max_points and len(times) > max_points:
            times, series = decimate(times, series, max_points)
        return {"t": times, "series": series}

    def _samples(
        self, rings: dict[str, list[Sample]], start: int, end: int, bucket_ms: int | None
    ) -> dict[str, list[Sample]]:
        out = {}
        for name, ring in rings.items():
            mem_start = ring[0][0] if ring else end + 1
            stop = min(mem_start, end + 1)
            older = self.store.older(name, start, stop, bucket_ms) if start < stop else []
            lo = bisect.bisect_left(ring, start, key=lambda s: s[0])
            hi = bisect.bisect_right(ring, end, key=lambda s: s[0])
            out[name] = older + ring[lo:hi]
        return out

    def close(self) -> None:
        self.store.close()


def open_historian(config: Config, data: Path) -> Historian:
    """SQLite in the data directory, or PostgreSQL when [historian] url is set."""
    if not config.historian_url:
        retention_h = SQLITE_RETENTION_H if config.retention_h is None else config.retention_h
        return Historian(SqliteStore(data / "history.sqlite", retention_h), config.memory_s)
    from hmi_web.historian_pg import PostgresStore

    return Historian(PostgresStore.connect(config), config.memory_s)


def extremes(rows: list[tuple[int, int, float | None]]) -> list[tuple[int, int, int, Any, int, Any]]:
    """(tag, span start, t of the least, least, t of the greatest, greatest) per tag and span."""
    spans: dict[tuple[int, int], list[Any]] = {}
    for tag, t, v in rows:
        e = spans.get((tag, t - t % EXTREMES_MS))
        if e is None:
            spans[(tag, t - t % EXTREMES_MS)] = [t, v, t, v]
        elif v is not None:
            if e[1] is None or v < e[1]:
                e[0], e[1] = t, v
            if e[3] is None or v > e[3]:
                e[2], e[3] = t, v
    return [(tag, b, *e) for (tag, b), e in spans.items()]


def _held(samples: list[Sample], times: list[int]) -> list[float | None]:
    column: list[float | None] = []
    last: float | None = None
    j = 0
    for t in times:
        while j < len(samples) and samples[j][0] <= t:
            last = samples[j][1]
            j += 1
        column.append(last)
    return column


def decimate(
    times: list[int], series: dict[str, list[float | None]], max_points: int
) -> tuple[list[int], dict[str, list[float | None]]]:
    """At most max_points samples: per bucket, the samples holding the first series' min and max."""
    buckets = max(1, max_points // 2)
    size = len(times) / buckets
    first = next(iter(series.values()), [])
    keep: list[int] = []
    for b in range(buckets):
        lo, hi = int(b * size), min(len(times), int((b + 1) * size))
        if lo >= hi:
            continue
        values = [(first[i], i) for i in range(lo, hi) if first and first[i] is not None]
        picks = sorted({min(values)[1], max(values)[1]}) if values else [lo]
        keep += picks
    return [times[i] for i in keep], {name: [col[i] for i in keep] for name, col in series.items()}
