"""`plclab plant`: run a simulated rig in real time as a Modbus TCP I/O module."""

from __future__ import annotations

import argparse
import asyncio
import math
import signal
import sys
import time
from pathlib import Path

from modbus_server.server import Limits, log_to_stderr
from plant_sim.config import ConfigError, load_config, parse_sets, read_toml
from plant_sim.device import Device
from plant_sim.iomap import RegisterMap
from plant_sim.panel import NAME as PANEL
from plant_sim.panel import PanelDevice, load_panel_config
from plant_sim.rigs import RIGS
from plant_sim.server import serve

PROG = "plclab plant"


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "plant",
        help="run a simulated rig (S1, S2, S3) as a Modbus TCP I/O module",
        description="Run a simulated rig in real time and publish its I/O module over Modbus TCP "
        "(the register map: --print-map, or docs/plant-io.md).",
    )
    parser.add_argument(
        "--rig", metavar="NAME", help=f"rig preset: {', '.join([*RIGS, PANEL])} (default silva2013)"
    )
    parser.add_argument("--config", metavar="FILE", help="TOML file overriding preset parameters")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="override one preset key over --config, VALUE in TOML (repeatable), e.g. model.l_t=0.07",
    )
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=5020, help="TCP port (default 5020; 0 = any free port)")
    parser.add_argument(
        "--theta0-deg", type=float, metavar="D", help="initial rod angle, 0 upright, 180 hanging"
    )
    parser.add_argument(
        "--max-connections",
        type=int,
        default=Limits.max_connections,
        metavar="N",
        help="Modbus clients served at a time; one more is closed at once "
        f"(default {Limits.max_connections})",
    )
    parser.add_argument(
        "--idle-timeout",
        type=float,
        default=Limits.idle_timeout_s,
        metavar="S",
        help="close a client that sends no request for S seconds "
        f"(default {Limits.idle_timeout_s:g}; 0: never)",
    )
    parser.add_argument("--print-map", action="store_true", help="print the rig's register map and exit")
    parser.set_defaults(handler=run)


def map_text(rig_map: RegisterMap) -> str:
    return (
        f"{rig_map.rig} I/O module register map: Modbus addresses from 0, 32-bit values in two registers "
        f"high word first.\n\n{rig_map.markdown()}"
    )


def run(args: argparse.Namespace) -> int:
    try:
        overrides = parse_sets(args.set)
        device: Device | PanelDevice
        rig = args.rig
        if rig is None and args.config is not None:  # the file may name its rig (rig = "panel")
            named = read_toml(Path(args.config)).get("rig")
            rig = named if isinstance(named, str) else None
        if rig == PANEL:  # the discrete panel: a plant of its own (plant_sim/panel.py)
            if args.theta0_deg is not None:
                raise ConfigError("--theta0-deg: the panel rig has no rod")
            device = PanelDevice(load_panel_config(args.config, overrides), clock=time.monotonic)
        else:
            if args.theta0_deg is not None:
                spec = RIGS.get(args.rig or "")
                if spec is not None and spec.family != "cart_pendulum":
                    raise ConfigError(
                        "--theta0-deg is for the cart-pendulum rigs; "
                        f"{spec.name} starts at rest at its origin"
                        + (" (its start angle: --set model.theta0_deg=D)" if spec.name == "ecp505" else "")
                    )
                overrides.setdefault("initial", {})["theta0_deg"] = args.theta0_deg
            device = Device(load_config(args.rig, args.config, overrides), clock=time.monotonic)
    except ConfigError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 2
    if args.print_map:
        print(map_text(device.io.map), end="")
        return 0
    if not 0 <= args.port <= 65535:
        print(f"{PROG}: --port {args.port} is not a TCP port (0..65535)", file=sys.stderr)
        return 2
    if args.max_connections < 1:
        print(f"{PROG}: --max-connections {args.max_connections} must be 1 or more", file=sys.stderr)
        return 2
    if not (math.isfinite(args.idle_timeout) and args.idle_timeout >= 0):
        print(
            f"{PROG}: --idle-timeout {args.idle_timeout:g} must be 0 (never) or more seconds", file=sys.stderr
        )
        return 2
    log_to_stderr()  # one line per client event (connected, refused, bad frame, ...), rate-limited
    limits = Limits(args.max_connections, args.idle_timeout)
    return asyncio.run(run_server(device, args.host, args.port, limits))


async def run_server(device: Device | PanelDevice, host: str, port: int, limits: Limits) -> int:
    stop = asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGTERM, signal.SIGINT):
        loop.add_signal_handler(sig, stop.set)
    name = device.io.map.rig

    def listening(bound_host: str, bound_port: int) -> None:
        print(
            f"{PROG}: {name} I/O module (Modbus TCP) listening on {bound_host}:{bound_port}; "
            f"its map: plclab plant --rig {name} --print-map",
            flush=True,
        )

    try:
        await serve(device, host, port, stop, listening, limits)
    except OSError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return 1
    print(f"{PROG}: stopped after {device.time:.1f} s ({device.overruns} overruns)", flush=True)
    return 0
