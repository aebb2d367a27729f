"""The HMI under load: PLC-to-browser latency, and what 20 WebSocket clients cost the HMI and the PLC.

Three processes as on the bench: `plclab runtime` (a 10 ms program), `plclab hmi` (default 50 ms
poll) and this script, which plays the browsers with the `websockets` client.

1. Latency: the script writes IN_V over Modbus straight to the PLC, the program copies it to OUT_V,
   and a WebSocket client times the message carrying the new OUT_V (one write every ~100 ms, random
   phase against the poll). The time includes the PLC applying the write at its next scan.
2. Load: the program changes 12 tags every scan, so each client gets a message every poll (20 Hz).
   Phases of PHASE_S with 0 and with 20 clients alternate over ROUNDS rounds (0, 20, then 20, 0,
   so that a drift of the machine weighs on both alike); in each, the HMI process's CPU (from /proc)
   and the PLC's p99 wake-up lateness (GET /api/stats after POST /api/plc/restart resets the
   statistics). One phase before the HMI starts gives the PLC alone. The verdict on "no measurable
   change" is a two-sided Mann-Whitney U test of the 20-client phases' p99 against the 0-client
   phases' (scipy): a change is measured when p < 0.05, the machine's own variation between phases
   of one kind being the yardstick.

Run: .venv/bin/python benchmarks/bench_hmi.py [--changes 200] [--phase-s 10] [--rounds 6]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import random
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import httpx
import websockets
from pymodbus.client import AsyncModbusTcpClient
from scipy.stats import mannwhitneyu

REPO = Path(__file__).resolve().parent.parent
PROGRAM = """PROGRAM MAIN
VAR
    IN_V : DINT;
    OUT_V : DINT;
    N : DINT;
    W : ARRAY[1..10] OF REAL;
    k : INT;
END_VAR
OUT_V := IN_V;
N := N + 1;
FOR k := 1 TO 10 DO
    W[k] := W[k] + 0.001 * INT_TO_REAL(k);
END_FOR;
END_PROGRAM
"""
PASSWORD = "bench-password"
CLIENTS = 20


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def wait_port(port: int, proc: subprocess.Popen, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit(f"a process exited early: {' '.join(map(str, proc.args))}")
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return
        except OSError:
            time.sleep(0.1)
    raise SystemExit(f"nothing listens on port {port}")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


async def session_cookie(http: httpx.AsyncClient) -> str:
    response = await http.post("/auth/login", json={"username": "admin", "password": PASSWORD})
    response.raise_for_status()
    return f"plclab_session={response.cookies['plclab_session']}"


async def latency(hmi_url: str, tags_port: int, in_address: int, changes: int) -> list[float]:
    async with httpx.AsyncClient(base_url=hmi_url) as http:
        cookie = await session_cookie(http)
    modbus = AsyncModbusTcpClient("127.0.0.1", port=tags_port, timeout=2, retries=0)
    await modbus.connect()
    times: list[float] = []
    ws_url = hmi_url.replace("http", "ws") + "/ws"
    async with websockets.connect(ws_url, additional_headers={"Cookie": cookie}) as ws:
        await ws.recv()  # snapshot
        for value in range(1, changes + 1):
            await asyncio.sleep(0.05 + random.random() * 0.1)
            words = modbus.convert_to_registers(value, modbus.DATATYPE.INT32)
            t0 = time.perf_counter()
            await modbus.write_registers(in_address, words)
            while True:
                message = json.loads(await ws.recv())
                if message.get("tags", {}).get("OUT_V", {}).get("v") == value:
                    times.append((time.perf_counter() - t0) * 1000)
                    break
    modbus.close()
    return times


async def load_phase(hmi_url: str, api: dict, hmi_pid: int, clients: int, phase_s: float) -> dict:
    async with httpx.AsyncClient(base_url=hmi_url) as http:
        cookie = await session_cookie(http)
    ws_url = hmi_url.replace("http", "ws") + "/ws"
    received = [0] * clients
    stop = asyncio.Event()

    async def client(i: int) -> None:
        async with websockets.connect(ws_url, additional_headers={"Cookie": cookie}) as ws:
            while not stop.is_set():
                try:
                    await asyncio.wait_for(ws.recv(), 1.0)
                    received[i] += 1
                except TimeoutError:
                    pass

    tasks = [asyncio.create_task(client(i)) for i in range(clients)]
    await asyncio.sleep(1.0)
    async with httpx.AsyncClient(**api) as plc:
        (await plc.post("/api/plc/restart")).raise_for_status()
        start_count = list(received)
        cpu0, t0 = cpu_seconds(hmi_pid), time.monotonic()
        await asyncio.sleep(phase_s)
        cpu1, t1 = cpu_seconds(hmi_pid), time.monotonic()
        stats = (await plc.get("/api/stats")).json()["MAIN"]
    stop.set()
    await asyncio.gather(*tasks)
    rate = [(r - s) / (t1 - t0) for r, s in zip(received, start_count, strict=True)]
    return {
        "clients": clients,
        "hmi_cpu_pct": 100 * (cpu1 - cpu0) / (t1 - t0),
        "plc_lateness_p99_us": stats["lateness_us_p99"],
        "plc_lateness_max_us": stats["lateness_us_max"],
        "messages_per_client_s": statistics.mean(rate) if rate else 0.0,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=200)
    parser.add_argument("--phase-s", type=float, default=10.0)
    parser.add_argument("--rounds", type=int, default=6)
    args = parser.parse_args()
    tags_port, api_port, hmi_port = free_port(), free_port(), free_port()
    procs: list[subprocess.Popen] = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        (tmp_path / "main.st").write_text(PROGRAM, encoding="utf-8")
        (tmp_path / "bench.toml").write_text(
            f'programs = ["main.st"]\n[task]\ninterval_ms = 10\n[tags]\nport = {tags_port}\n'
            f'writable = ["IN_V"]\n[api]\nport = {api_port}\n',
            encoding="utf-8",
        )
        env = {k: v for k, v in os.environ.items() if not k.startswith("PLCLAB_")}
        env |= {"PLCLAB_HMI_ADMIN_PASSWORD": PASSWORD, "PLCLAB_HMI_DATA": str(tmp_path / "hmi")}
        plclab = [sys.executable, "-m", "plc_runtime.cli"]
        try:
            runtime = subprocess.Popen(
                [*plclab, "runtime", "--project", str(tmp_path / "bench.toml")],
                cwd=REPO,
                env=env,
                stdout=subprocess.DEVNULL,
            )
            procs.append(runtime)
            wait_port(api_port, runtime)
            api_url = f"http://127.0.0.1:{api_port}"
            token_file = tmp_path / "bench.state" / "api.token"  # made before the API's port answered
            api = {
                "base_url": api_url,
                "headers": {"Authorization": f"Bearer {token_file.read_text().strip()}"},
            }
            tag_list = httpx.get(f"{api_url}/api/tags").json()["tags"]
            address = {t["name"]: t["address"] for t in tag_list}
            results: dict = {"phases": []}
            results["phases"].append(asyncio.run(no_hmi_phase(api, args.phase_s)))
            hmi = subprocess.Popen(
                [
                    *plclab,
                    "hmi",
                    "--plc",
                    f"127.0.0.1:{tags_port}",
                    "--api",
                    api_url,
                    "--api-token-file",
                    str(token_file),
                    "--port",
                    str(hmi_port),
                ],
                cwd=REPO,
                env=env,
                stdout=subprocess.DEVNULL,
            )
            procs.append(hmi)
            wait_port(hmi_port, hmi)
            hmi_url = f"http://127.0.0.1:{hmi_port}"
            time.sleep(1.0)
            times = asyncio.run(latency(hmi_url, tags_port, address["IN_V"], args.changes))
            q = statistics.quantiles(times, n=100)
            results["latency_ms"] = {"n": len(times), "p50": q[49], "p95": q[94], "max": max(times)}
            for r in range(args.rounds):
                for clients in (0, CLIENTS) if r % 2 == 0 else (CLIENTS, 0):
                    results["phases"].append(
                        asyncio.run(load_phase(hmi_url, api, hmi.pid, clients, args.phase_s))
                    )
        finally:
            for proc in procs[::-1]:
                proc.terminate()
                proc.wait(10)
    report(results)


async def no_hmi_phase(api: dict, phase_s: float) -> dict:
    async with httpx.AsyncClient(**api) as plc:
        (await plc.post("/api/plc/restart")).raise_for_status()
        await asyncio.sleep(phase_s)
        stats = (await plc.get("/api/stats")).json()["MAIN"]
    return {
        "clients": "no HMI",
        "hmi_cpu_pct": 0.0,
        "plc_lateness_p99_us": stats["lateness_us_p99"],
        "plc_lateness_max_us": stats["lateness_us_max"],
        "messages_per_client_s": 0.0,
    }


def report(results: dict) -> None:
    lat = results["latency_ms"]
    print(
        f"PLC tag change -> WebSocket client, {lat['n']} changes, 50 ms poll: "
        f"p50 {lat['p50']:.1f} ms, p95 {lat['p95']:.1f} ms, max {lat['max']:.1f} ms"
    )
    print("| phase | WebSocket clients | HMI CPU | PLC lateness p99 | PLC lateness max | messages/client/s |")
    print("|---|---|---|---|---|---|")
    for n, p in enumerate(results["phases"]):
        print(
            f"| {n} | {p['clients']} | {p['hmi_cpu_pct']:.1f} % | {p['plc_lateness_p99_us']:.0f} µs | "
            f"{p['plc_lateness_max_us']:.0f} µs | {p['messages_per_client_s']:.1f} |"
        )
    by = {c: [p for p in results["phases"] if p["clients"] == c] for c in (0, CLIENTS)}
    for c, phases in by.items():
        p99 = [p["plc_lateness_p99_us"] for p in phases]
        cpu = statistics.median(p["hmi_cpu_pct"] for p in phases)
        print(
            f"{c} clients, {len(p99)} phases: HMI CPU median {cpu:.1f} %, PLC p99 lateness median "
            f"{statistics.median(p99):.0f} µs (range {min(p99):.0f}-{max(p99):.0f})"
        )
    if all(len(phases) >= 2 for phases in by.values()):
        test = mannwhitneyu(
            [p["plc_lateness_p99_us"] for p in by[CLIENTS]], [p["plc_lateness_p99_us"] for p in by[0]]
        )
        verdict = "a measurable change" if test.pvalue < 0.05 else "no measurable change"
        print(f"PLC p99 lateness, {CLIENTS} clients against 0: Mann-Whitney p = {test.pvalue:.2f}, {verdict}")


if __name__ == "__main__":
    main()
