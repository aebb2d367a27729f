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

3. Scale (`--tags 5000 --clients 20`): a generated project (benchmarks/plant_scale.py) whose 5,000
   variables all change every scan, polled at 10 Hz, 24 h of 10 Hz history for its 8 trend pens
   written into the HMI's historian before it starts, and CLIENTS - 1 WebSocket clients plus one
   real chromium (Debian's /usr/bin/chromium through Playwright) on the tag table. Printed: the
   set-point write -> every WebSocket client latency p50/p95 (each client times each change), the
   HMI process's CPU, the bytes per client per second, and from the page: rows in the DOM, the
   time to show the table, to filter it, frame intervals while scrolling and while values change
   (p95, and long tasks over 50 ms), and the 24 h trend of 8 pens from the click to drawn.

Run: .venv/bin/python benchmarks/bench_hmi.py [--changes 200] [--phase-s 10] [--rounds 6]
     .venv/bin/python benchmarks/bench_hmi.py --tags 5000 --clients 20 [--seconds 30] [--profile FILE]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math
import os
import random
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import httpx
import websockets
from pymodbus.client import AsyncModbusTcpClient
from scipy.stats import mannwhitneyu

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO / "benchmarks"))
import plant_scale  # noqa: E402  (the generator beside this script)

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
    parser.add_argument("--tags", type=int, default=0, help="scale mode: a generated project of N tags")
    parser.add_argument("--clients", type=int, default=CLIENTS, help="scale mode: WebSocket clients")
    parser.add_argument("--seconds", type=float, default=30.0, help="scale mode: the measured phase")
    parser.add_argument("--history-hz", type=int, default=10, help="scale mode: the 24 h prefill's rate")
    parser.add_argument("--no-browser", action="store_true", help="scale mode: WebSocket clients only")
    parser.add_argument("--profile", type=Path, help="scale mode: run the HMI under cProfile, stats here")
    args = parser.parse_args()
    if args.tags:
        scale(args)
        return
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


# ---- scale mode ------------------------------------------------------------------------------------


def prefill_history(data: Path, pens: list[str], hz: int, now_ms: int) -> float:
    """24 h of `hz` samples for each pen, written as the HMI's own flushes write them; seconds taken."""
    from hmi_web.historian import SqliteStore
    from hmi_web.store import private_dir

    private_dir(data)
    store = SqliteStore(data / "history.sqlite", 25.0)
    t0 = time.perf_counter()
    step = 1000 // hz
    start = now_ms - 86_400_000
    for hour in range(24):
        first = start + hour * 3_600_000
        pending = [
            (name, t, 50.0 + 40.0 * math.sin((t / 600_000.0) + i) + random.random())
            for t in range(first, first + 3_600_000, step)
            for i, name in enumerate(pens)
        ]
        store.write(pending, first + 3_600_000)
    store.close()
    return time.perf_counter() - t0


class ScaleClients:
    """CLIENTS WebSocket clients on their own loop in a thread, each timing each set-point change."""

    def __init__(self, url: str, cookie: str, clients: int) -> None:
        self.url, self.cookie, self.clients = url.replace("http", "ws") + "/ws", cookie, clients
        self.pattern = re.compile(r'"SP_01":\{"v":(-?[0-9.e+]+)')
        self.sent: dict[float, float] = {}  # value -> perf_counter at the write
        self.latency_ms: list[float] = []
        self.bytes = [0] * clients
        self.messages = [0] * clients
        self.stop = threading.Event()
        self.ready = threading.Event()
        self.thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)

    async def _run(self) -> None:
        tasks = [asyncio.create_task(self._client(i)) for i in range(self.clients)]
        await asyncio.gather(*tasks)

    async def _client(self, i: int) -> None:
        async with websockets.connect(
            self.url, additional_headers={"Cookie": self.cookie}, max_size=None
        ) as ws:
            await ws.recv()  # the snapshot
            if i == self.clients - 1:
                self.ready.set()
            seen: set[float] = set()
            while not self.stop.is_set():
                try:
                    text = await asyncio.wait_for(ws.recv(), 1.0)
                except TimeoutError:
                    continue
                now = time.perf_counter()
                self.bytes[i] += len(text)
                self.messages[i] += 1
                match = self.pattern.search(text)
                if match:
                    value = float(match.group(1))
                    if value in self.sent and value not in seen:
                        seen.add(value)
                        self.latency_ms.append((now - self.sent[value]) * 1000)


async def write_setpoints(tags_port: int, address: int, changes: int, clients: ScaleClients) -> None:
    modbus = AsyncModbusTcpClient("127.0.0.1", port=tags_port, timeout=2, retries=0)
    await modbus.connect()
    for value in range(1, changes + 1):
        await asyncio.sleep(0.2 + random.random() * 0.1)
        words = modbus.convert_to_registers(float(value), modbus.DATATYPE.FLOAT32)
        clients.sent[float(value)] = time.perf_counter()
        await modbus.write_registers(address, words)
    modbus.close()


async def poll_floor(tags_port: int, tag_list: dict, address: int, changes: int) -> list[float]:
    """The floor under the HMI's latency, in the same run: the HMI's own poller alone (no server, no
    client) at the same 10 Hz over the same tags, timing the same set-point writes."""
    from hmi_web.poller import DevicePoller, HostPort
    from hmi_web.tagdb import TagDB, parse_json

    db = TagDB()
    db.set_device("plc", parse_json(tag_list, "the tag map"), {}, 32)
    sent: dict[float, float] = {}
    times: list[float] = []

    def seen(_device: str, _changed: list) -> None:
        tag = db.get("SP_01")
        if tag is not None and tag.value in sent:
            times.append((time.perf_counter() - sent.pop(tag.value)) * 1000)  # type: ignore[arg-type]

    poller = DevicePoller("plc", HostPort("127.0.0.1", tags_port), db, 100, 500, seen)
    task = asyncio.create_task(poller.run())
    modbus = AsyncModbusTcpClient("127.0.0.1", port=tags_port, timeout=2, retries=0)
    await modbus.connect()
    for value in range(1, changes + 1):
        await asyncio.sleep(0.2 + random.random() * 0.1)
        sent[-float(value)] = time.perf_counter()
        await modbus.write_registers(
            address, modbus.convert_to_registers(-float(value), modbus.DATATYPE.FLOAT32)
        )
    modbus.close()
    poller.stop()
    task.cancel()
    return times


def quantiles(times: list[float]) -> str:
    if len(times) < 3:
        return f"{len(times)} samples"
    q = statistics.quantiles(times, n=100)
    return f"p50 {q[49]:.0f} ms, p95 {q[94]:.0f} ms, max {max(times):.0f} ms"


PAGE_PROBE = """async ([filter, selector]) => {
  const wrap = document.querySelector('#screen-tags .tags-table-wrap');
  const frames = async (ms, step) => {
    const gaps = []; let last = performance.now(); const end = last + ms;
    while (performance.now() < end) {
      await new Promise(requestAnimationFrame);
      const now = performance.now(); gaps.push(now - last); last = now;
      if (step) step();
    }
    gaps.sort((a, b) => a - b);
    return { p95: gaps[Math.floor(gaps.length * 0.95)], max: gaps[gaps.length - 1], n: gaps.length };
  };
  const longTasks = [];
  new PerformanceObserver((l) => longTasks.push(...l.getEntries().map((e) => e.duration)))
    .observe({ type: 'longtask' });
  const out = { rows: document.querySelectorAll('#screen-tags tbody tr').length };
  out.live = await frames(3000, null);
  out.liveLong = longTasks.splice(0).length;
  let dir = 1;
  out.scroll = await frames(3000, () => {
    wrap.scrollTop += dir * 400;
    if (wrap.scrollTop + wrap.clientHeight >= wrap.scrollHeight - 1 || wrap.scrollTop <= 0) dir = -dir;
  });
  out.scrollLong = longTasks.splice(0);
  out.rowsScrolled = document.querySelectorAll('#screen-tags tbody tr').length;
  const input = document.querySelector('#tag-filter');
  const t0 = performance.now();
  input.value = filter; input.dispatchEvent(new Event('input'));
  await new Promise(requestAnimationFrame);
  out.filterMs = performance.now() - t0;
  out.filterCount = document.querySelector(selector).textContent;
  input.value = ''; input.dispatchEvent(new Event('input'));
  return out;
}"""


def measure_page(url: str, pens: list[str]) -> dict:
    """One chromium on the tag table and the trend screen; figures measured inside the page."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=["--no-sandbox"], headless=True)
        page = browser.new_page(viewport={"width": 1440, "height": 900})
        page.goto(url)
        page.fill("#login-user", "admin")
        page.fill("#login-pass", PASSWORD)
        page.click("#login-form button[type=submit]")
        page.wait_for_function("document.querySelector('#st-link b').textContent === 'connected'")
        t0 = time.perf_counter()
        page.click("a[data-screen=tags]")
        page.wait_for_selector('#screen-tags tr[data-tag="A01_FT_0000"] td.q-good')
        out = {"table_ms": (time.perf_counter() - t0) * 1000}
        out |= page.evaluate(PAGE_PROBE, ["a03_tt", "#screen-tags .tags-tools .dim"])
        page.click("a[data-screen=trends]")
        page.wait_for_selector("#trend-pens input")
        for box in page.eval_on_selector_all("#trend-pens input:checked", "boxes => boxes.map(b => b.value)"):
            if box not in pens:
                page.uncheck(f'#trend-pens input[value="{box}"]')  # each change draws the boxes again
        for pen in pens:
            page.check(f'#trend-pens input[value="{pen}"]')
        page.wait_for_function(
            f"document.querySelectorAll('#trend-chart .u-series').length === {len(pens) + 1}"
        )
        page.wait_for_timeout(500)
        t0 = time.perf_counter()
        page.select_option("#trend-window", str(24 * 3600))
        page.wait_for_function("document.querySelector('#trend-chart').dataset.span >= 86000000")
        out["trend_ms"] = (time.perf_counter() - t0) * 1000
        out["trend_points"] = int(page.get_attribute("#trend-chart", "data-points") or 0)
        browser.close()
    return out


def scale(args: argparse.Namespace) -> None:
    tags_port, api_port, hmi_port = free_port(), free_port(), free_port()
    procs: list[subprocess.Popen] = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp_path = Path(tmp)
        made = plant_scale.write(tmp_path, args.tags, tags_port, api_port)
        env = {k: v for k, v in os.environ.items() if not k.startswith("PLCLAB_")}
        env |= {"PLCLAB_HMI_ADMIN_PASSWORD": PASSWORD, "PLCLAB_HMI_DATA": str(tmp_path / "hmi")}
        plclab = [sys.executable, "-m", "plc_runtime.cli"]
        fill_s = prefill_history(tmp_path / "hmi", made.pens, args.history_hz, int(time.time() * 1000))
        print(f"prefilled 24 h x {len(made.pens)} pens at {args.history_hz} Hz in {fill_s:.1f} s", flush=True)
        try:
            runtime = subprocess.Popen(
                [*plclab, "runtime", "--project", str(made.project)],
                cwd=REPO,
                env=env,
                stdout=subprocess.DEVNULL,
            )
            procs.append(runtime)
            wait_port(api_port, runtime, timeout=120)
            api_url = f"http://127.0.0.1:{api_port}"
            token_file = made.project.with_suffix(".state") / "api.token"
            tag_map = httpx.get(f"{api_url}/api/tags", timeout=30).json()
            address = {t["name"]: t["address"] for t in tag_map["tags"]}
            changes = int(args.seconds / 0.25)
            floor = asyncio.run(poll_floor(tags_port, tag_map, address["SP_01"], changes // 2))
            floor_load = os.getloadavg()[0]
            profile = ["-m", "cProfile", "-o", str(args.profile)] if args.profile else []
            hmi_cmd = [
                sys.executable,
                *profile,
                "-m",
                "plc_runtime.cli",
                "hmi",
                "--plc",
                f"127.0.0.1:{tags_port}",
            ]
            hmi = subprocess.Popen(
                [
                    *hmi_cmd,
                    *("--api", api_url, "--api-token-file", str(token_file), "--port", str(hmi_port)),
                    *("--config", str(made.hmi_config)),
                ],
                cwd=REPO,
                env=env,
                stdout=subprocess.DEVNULL,
            )
            procs.append(hmi)
            wait_port(hmi_port, hmi, timeout=60)
            hmi_url = f"http://127.0.0.1:{hmi_port}"
            time.sleep(2.0)
            cookie = asyncio.run(_cookie(hmi_url))
            browser = 0 if args.no_browser else 1
            clients = ScaleClients(hmi_url, cookie, args.clients - browser)
            clients.thread.start()
            clients.ready.wait(60)
            page: dict = {}
            if browser:
                pager = threading.Thread(target=lambda: page.update(measure_page(hmi_url, made.pens)))
                pager.start()
            cpu0, t0 = cpu_seconds(hmi.pid), time.monotonic()
            own0, plc0 = cpu_seconds(os.getpid()), cpu_seconds(runtime.pid)
            bytes0, messages0 = sum(clients.bytes), sum(clients.messages)
            asyncio.run(write_setpoints(tags_port, address["SP_01"], changes, clients))
            cpu1, t1 = cpu_seconds(hmi.pid), time.monotonic()
            own1, plc1 = cpu_seconds(os.getpid()), cpu_seconds(runtime.pid)
            bytes1, messages1, load = sum(clients.bytes), sum(clients.messages), os.getloadavg()[0]
            if browser:
                pager.join()
            clients.stop.set()
            clients.thread.join(10)
        finally:
            for proc in procs[::-1]:
                proc.send_signal(2) if proc is procs[-1] and args.profile else proc.terminate()
                proc.wait(30)
    lat = sorted(clients.latency_ms)
    print(
        f"{args.tags} tags at 10 Hz, {args.clients} clients ({clients.clients} WebSocket + "
        f"{browser} chromium), {t1 - t0:.0f} s, load average {load:.1f}"
    )
    print(f"set-point -> WebSocket client: {len(lat)} deliveries of {changes} changes, {quantiles(lat)}")
    print(
        f"floor, the poller alone before the HMI started (load average {floor_load:.1f}): "
        f"{len(floor)} changes, {quantiles(floor)}"
    )
    print(
        f"HMI CPU {100 * (cpu1 - cpu0) / (t1 - t0):.0f} % of one core; "
        f"{(bytes1 - bytes0) / (t1 - t0) / max(1, clients.clients) / 1e6:.2f} MB/s and "
        f"{(messages1 - messages0) / (t1 - t0) / max(1, clients.clients):.1f} messages/s per client; "
        f"the runtime {100 * (plc1 - plc0) / (t1 - t0):.0f} %, "
        f"this script {100 * (own1 - own0) / (t1 - t0):.0f} %"
    )
    if page:
        print(
            f"page: {page['rows']} rows in the DOM ({page['rowsScrolled']} after scrolling), table shown in "
            f"{page['table_ms']:.0f} ms, filter ({page['filterCount']}) in {page['filterMs']:.0f} ms"
        )
        print(
            f"frames p95/max: {page['live']['p95']:.0f}/{page['live']['max']:.0f} ms live "
            f"({page['liveLong']} long tasks), {page['scroll']['p95']:.0f}/{page['scroll']['max']:.0f} ms "
            f"scrolling ({len(page['scrollLong'])} long tasks)"
        )
        print(
            f"trend 24 h x {len(made.pens)} pens: drawn in {page['trend_ms']:.0f} ms, "
            f"{page['trend_points']} points"
        )


async def _cookie(url: str) -> str:
    async with httpx.AsyncClient(base_url=url) as http:
        return await session_cookie(http)


if __name__ == "__main__":
    main()
