"""Every third-party module the shipped packages import is declared in pyproject.toml.

Imports at module level need a core dependency (`pip install plclab` must run every command);
imports inside a function (an optional feature, such as a plot) may come from an extra, and the
design package, which is optional as a whole, may use the `design` extra at module level.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("plc_runtime", "plant_sim", "hmi_web", "modbus_server", "design")
OPTIONAL_PACKAGES = {"design": "design"}  # package -> the extra it may use at module level
# optional modules of a core package -> the extra they may use at module level (started only when on)
OPTIONAL_MODULES = {
    "plc_runtime/server/opcua_process.py": "opcua",
    "plc_runtime/server/mqtt_process.py": "mqtt",
    "plc_runtime/server/sparkplug_b_pb2.py": "mqtt",
}


def _names(requirements: list[str]) -> set[str]:
    return {re.split(r"[<>=!~\[; ]", r, maxsplit=1)[0].lower().replace("_", "-") for r in requirements}


def _imports(path: Path) -> list[tuple[str, bool, int]]:
    """(top-level module, at module level, line) of each absolute import in the file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        blocks = [parent for parent in tree.body if isinstance(parent, ast.If | ast.Try)]
        top_level = node in tree.body or any(node in block.body for block in blocks)
        found += [(name.split(".")[0], top_level, node.lineno) for name in names]
    return found


def test_every_third_party_import_is_a_declared_dependency() -> None:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    core = _names(project["dependencies"])
    extras = {name: _names(reqs) for name, reqs in project["optional-dependencies"].items()}
    shipped = set(PACKAGES) | set(sys.stdlib_module_names)
    distributions = packages_distributions()
    missing = []
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            for module, top_level, line in _imports(path):
                if module in shipped or module == "__future__":
                    continue
                allowed = set(core)
                if package in OPTIONAL_PACKAGES:
                    allowed |= extras[OPTIONAL_PACKAGES[package]]
                if (optional := OPTIONAL_MODULES.get(path.relative_to(ROOT).as_posix())) is not None:
                    allowed |= extras[optional]
                if not top_level:
                    allowed |= set().union(*extras.values())
                dists = {d.lower().replace("_", "-") for d in distributions.get(module, [module])}
                if not dists & allowed:
                    where = "module level" if top_level else "in a function"
                    missing.append(f"{path.relative_to(ROOT)}:{line}: {module} ({where})")
    assert not missing, "imports not declared in pyproject.toml:\n" + "\n".join(missing)


BLOCK_EXTRAS = """
import importlib.abc, sys
class Absent(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {"control", "cvxpy", "clarabel", "matplotlib", "asyncua"}:
            raise ImportError(f"No module named {name!r} (the design and opcua extras are not installed)")
sys.meta_path.insert(0, Absent())
from plc_runtime.cli import main
sys.exit(main(sys.argv[1:]))
"""


def test_the_command_line_starts_without_the_design_and_opcua_extras() -> None:
    """`pip install plclab` without `[design]` or `[opcua]`: every command but the design methods
    and the OPC UA server still runs."""
    for argv in (["--help"], ["design", "--help"], ["tags", "--help"], ["runtime", "--help"]):
        done = subprocess.run(
            [sys.executable, "-c", BLOCK_EXTRAS, *argv], capture_output=True, text=True, timeout=60, cwd=ROOT
        )
        assert done.returncode == 0 and "Traceback" not in done.stderr, (argv, done.stderr)


def test_the_opcua_server_without_its_extra_is_one_clear_error(tmp_path) -> None:
    (tmp_path / "main.st").write_text("PROGRAM MAIN\nVAR n : INT; END_VAR\nn := n + 1;\nEND_PROGRAM\n")
    project = tmp_path / "p.toml"
    project.write_text('programs = ["main.st"]\nwatch = false\n[tags]\nport = 0\n[api]\nport = 0\n')
    argv = ["runtime", "--project", str(project), "--opcua", "0"]
    done = subprocess.run(
        [sys.executable, "-c", BLOCK_EXTRAS, *argv], capture_output=True, text=True, timeout=60, cwd=ROOT
    )
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert "the OPC UA server needs the opcua extra: pip install 'plclab[opcua]'" in done.stderr
