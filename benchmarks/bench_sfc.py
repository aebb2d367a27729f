"""Scan cost of an SFC chart against the ladder program doing the same job, in the same run.

ladder_programs/traffic_light_sfc.st (7 steps, 10 transitions, 6 action control blocks, lowered to
ST) against ladder_programs/traffic_light.ld (three TONs), each scanned on a virtual 10 ms clock;
the best of REPEATS runs of SCANS scans. Run: .venv/bin/python benchmarks/bench_sfc.py
"""

from __future__ import annotations

import time
from pathlib import Path

from plc_runtime.loader import load_files

ROOT = Path(__file__).resolve().parent.parent
SCANS = 50_000
REPEATS = 5


def per_scan_us(path: Path) -> float:
    plc = load_files([path]).instantiate()
    best = float("inf")
    for r in range(REPEATS):
        start = time.perf_counter()
        for k in range(SCANS):
            plc.scan((r * SCANS + k) * 10_000)
        best = min(best, time.perf_counter() - start)
    return best / SCANS * 1e6


def main() -> None:
    for name in ("traffic_light_sfc.st", "traffic_light.ld"):
        print(f"{name}: {per_scan_us(ROOT / 'ladder_programs' / name):.1f} us per scan")


if __name__ == "__main__":
    main()
