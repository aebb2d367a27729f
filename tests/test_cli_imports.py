"""A command imports only what it uses: `plclab sim` runs without numpy, the design methods or the HMI."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LOADED = """
import contextlib, io, sys
from plc_runtime.cli import main
with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
    main(sys.argv[1:])
print(" ".join(sorted({name.split(".")[0] for name in sys.modules})))
"""


def loaded(*argv: str) -> set[str]:
    done = subprocess.run(
        [sys.executable, "-c", LOADED, *argv],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=ROOT,
        check=True,
    )
    return set(done.stdout.split())


def test_plclab_sim_loads_neither_numpy_nor_the_design_methods_nor_the_hmi(tmp_path) -> None:
    for name in ("silva2013.toml", "silva2013.st"):
        shutil.copy(ROOT / "ladder_programs" / name, tmp_path / name)
    modules = loaded("sim", "--project", str(tmp_path / "silva2013.toml"), "--duration", "0.05")
    assert "plc_runtime" in modules and "plant_sim" in modules
    assert not modules & {"numpy", "scipy", "control", "matplotlib", "design", "hmi_web", "pymodbus"}


def test_the_design_methods_and_the_whole_help_still_load_what_they_need() -> None:
    assert {"numpy", "design"} <= loaded("design", "place", "--help")
    assert {"design", "hmi_web"} <= loaded("--help")
