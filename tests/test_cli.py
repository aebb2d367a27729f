"""The `plclab` entry point: help, version, usage errors."""

from __future__ import annotations

import re

from plc_runtime import __version__

COMMANDS = {
    "check",
    "classroom",
    "demo",
    "design",
    "exec",
    "grade",
    "hmi",
    "ladder",
    "plant",
    "runtime",
    "sim",
    "tags",
}


def test_help_lists_every_command(run_plclab):
    result = run_plclab("--help")
    assert result.returncode == 0
    listed = set(re.findall(r"^    (\w+)", result.stdout.split("commands:", 1)[1], re.MULTILINE))
    assert listed == COMMANDS


def test_version(run_plclab):
    result = run_plclab("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"plclab {__version__}"


def test_no_command_prints_help_and_fails(run_plclab):
    result = run_plclab()
    assert result.returncode == 2
    assert "usage: plclab" in result.stdout


def test_unknown_command_is_a_usage_error(run_plclab):
    result = run_plclab("frobnicate")
    assert result.returncode == 2
    assert "invalid choice" in result.stderr
    assert "Traceback" not in result.stderr


def test_design_lists_its_methods(run_plclab):
    result = run_plclab("design", "--help")
    listed = set(re.findall(r"^    (\w[\w-]*)", result.stdout.split("methods:", 1)[1], re.MULTILINE))
    assert {"identify", "place", "lqr", "sylvester", "check"} <= listed
