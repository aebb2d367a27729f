"""The `plclab` command line: one entry point, one subcommand per capability that exists.

Each package contributes its subcommands through a `register(subparsers)` function; a handler
returns the process exit code and reports a user's mistake itself (one clear message, no traceback).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from design import cli as design_cli
from hmi_web import cli as hmi_cli
from plant_sim import cli as plant_cli
from plc_runtime import __version__
from plc_runtime.commands import check_exec, classroom, demo, design_check, grade, ladder, runtime_sim, tags


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="plclab",
        description="PLC training bench: soft-PLC runtime, simulated cart-pendulum rig, SCADA web HMI.",
    )
    parser.add_argument("--version", action="version", version=f"plclab {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND")
    for register in (
        demo.register,
        classroom.register,
        hmi_cli.register,
        ladder.register,
        plant_cli.register,
        check_exec.register,
        runtime_sim.register,
        grade.register,
        tags.register,
    ):
        register(subparsers)
    design_check.register(design_cli.register(subparsers))  # the method that runs a program
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler = getattr(args, "handler", None)
    if handler is None:
        parser.print_help()
        return 2
    try:
        return int(handler(args))
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
