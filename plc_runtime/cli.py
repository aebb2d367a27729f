"""The `plclab` command line: one entry point, one subcommand per capability that exists.

Each package contributes its subcommands through a `register(subparsers)` function; a handler
returns the process exit code and reports a user's mistake itself (one clear message, no traceback).
A command line that names its command imports only the module that registers it (`plclab sim`
never loads numpy or the HMI); `plclab --help` and a mistyped command register them all.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from plc_runtime import __version__

# The module whose `register(subparsers)` adds each command, in the order of `plclab --help`.
REGISTRARS = {
    "demo": "plc_runtime.commands.demo",
    "classroom": "plc_runtime.commands.classroom",
    "hmi": "hmi_web.cli",
    "ladder": "plc_runtime.commands.ladder",
    "plant": "plant_sim.cli",
    "check": "plc_runtime.commands.check_exec",
    "exec": "plc_runtime.commands.check_exec",
    "runtime": "plc_runtime.commands.runtime_sim",
    "sim": "plc_runtime.commands.runtime_sim",
    "grade": "plc_runtime.commands.grade",
    "tags": "plc_runtime.commands.tags",
    "design": "design.cli",
}


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The whole command line, or with `command` only the module that registers it."""
    parser = argparse.ArgumentParser(
        prog="plclab",
        description="PLC training bench: soft-PLC runtime, simulated cart-pendulum rig, SCADA web HMI.",
    )
    parser.add_argument("--version", action="version", version=f"plclab {__version__}")
    subparsers = parser.add_subparsers(title="commands", metavar="COMMAND")
    wanted = [REGISTRARS[command]] if command in REGISTRARS else REGISTRARS.values()
    for module in dict.fromkeys(wanted):
        if module == "design.cli":
            from design import cli as design_cli
            from plc_runtime.commands import design_check

            design_check.register(design_cli.register(subparsers))  # the method that runs a program
        else:
            importlib.import_module(module).register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv[0] if argv else None)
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
