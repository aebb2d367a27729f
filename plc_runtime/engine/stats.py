"""Per-task scan statistics: execution time and wake-up lateness, cycles and overruns.

Recording is two array stores per scan. min / mean / max cover every scan since the last reset
and are always current; p99 covers the last WINDOW scans (a ring), computed at most every CACHE_S,
after a scan (`settle`) or when a snapshot is asked for, so a tag server publishing every scan
neither sorts nor builds a snapshot in the scan (`figure`).
"""

from __future__ import annotations

import time
from array import array
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

WINDOW = 8192
CACHE_S = 0.25


@dataclass(frozen=True)
class TaskStats:
    """RUN scans since the last restart (p99: the last 8192 scans). Times in µs; `lateness` is
    wake-up time minus the deadline, `exec` the scan's own time."""

    interval_us: int
    cycles: int
    overruns: int
    exec_us_min: float
    exec_us_mean: float
    exec_us_p99: float
    exec_us_max: float
    lateness_us_min: float
    lateness_us_mean: float
    lateness_us_p99: float
    lateness_us_max: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


class StatsRecorder:
    """Accumulates one task's figures; written by the scan thread, read by any thread."""

    def __init__(self, interval_us: int) -> None:
        self.interval_us = interval_us
        self.reset()

    def reset(self) -> None:
        self.cycles = 0
        self.overruns = 0
        self._exec = array("d", bytes(8 * WINDOW))
        self._late = array("d", bytes(8 * WINDOW))
        self._sum = [0.0, 0.0]
        self._min = [float("inf"), float("inf")]
        self._max = [0.0, 0.0]
        self._p99 = (0.0, 0.0)
        self._p99_at = -CACHE_S
        self._snapshot: TaskStats | None = None

    def record(self, exec_us: float, lateness_us: float) -> None:
        i = self.cycles % WINDOW
        self._exec[i] = exec_us
        self._late[i] = lateness_us
        self.cycles += 1
        s, lo, hi = self._sum, self._min, self._max
        s[0] += exec_us
        s[1] += lateness_us
        if exec_us < lo[0]:
            lo[0] = exec_us
        if exec_us > hi[0]:
            hi[0] = exec_us
        if lateness_us < lo[1]:
            lo[1] = lateness_us
        if lateness_us > hi[1]:
            hi[1] = lateness_us

    def recent(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(exec µs, lateness µs) of the last n scans (n <= WINDOW), oldest first: for benchmarks."""
        import numpy as np  # here: a lockstep run never loads numpy

        n = min(n, self.cycles, WINDOW)
        order = (np.arange(self.cycles - n, self.cycles) % WINDOW).astype(np.intp)
        return np.frombuffer(self._exec, dtype=np.float64)[order], np.frombuffer(
            self._late, dtype=np.float64
        )[order]

    def figure(self, name: str) -> float:
        """One figure of the snapshot (`exec_us_p99`, ...), without making one: what a status tag
        reads at every publish. p99 is the cached one (`settle` keeps it fresh)."""
        n = self.cycles
        if n == 0:
            return 0.0
        kind, which = name.rsplit("_", 1)
        k = 0 if kind == "exec_us" else 1
        if which == "mean":
            return self._sum[k] / n
        if which == "p99":
            return self._p99[k]
        return (self._min if which == "min" else self._max)[k]

    def settle(self, now: float) -> None:
        """Recompute the cached p99 when it is older than CACHE_S: the scan thread calls this after a
        scan's time is recorded, so the sort is outside the scan it would otherwise slow down."""
        if now - self._p99_at >= CACHE_S and self.cycles:
            import numpy as np  # here: a lockstep run never loads numpy

            k = min(self.cycles, WINDOW)
            window = [np.frombuffer(a, dtype=np.float64)[:k] for a in (self._exec, self._late)]
            self._p99 = (float(np.percentile(window[0], 99)), float(np.percentile(window[1], 99)))
            self._p99_at = now

    def snapshot(self) -> TaskStats:
        """The figures now; the same object until the next scan is recorded (status tags read it often)."""
        n = self.cycles
        if self._snapshot is not None and self._snapshot.cycles == n:
            return self._snapshot
        self._snapshot = self._compute(n)
        return self._snapshot

    def _compute(self, n: int) -> TaskStats:
        if n == 0:
            return TaskStats(self.interval_us, 0, self.overruns, *([0.0] * 8))
        self.settle(time.perf_counter())
        lo, hi, total = self._min, self._max, self._sum
        return TaskStats(
            self.interval_us, n, self.overruns,
            lo[0], total[0] / n, self._p99[0], hi[0],
            lo[1], total[1] / n, self._p99[1], hi[1],
        )  # fmt: skip
