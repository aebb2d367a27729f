"""A generated plant-sized project: N exported variables that all change every scan.

The HMI's scale benchmark (bench_hmi.py --tags N) and the browser tests of the tag table at plant
scale run it with the real runtime and tag server. Tags are named like a plant's instrument list
(area, instrument kind, loop number: `A03_TT_0412`), a fifth each of flows, temperatures, pressures
and levels (REAL, ramping) and valve feedbacks (BOOL, toggling), so filtering by area or kind
narrows the table the way it does on a real site. `SP_*` set-points (REAL) are writable.

Run: .venv/bin/python benchmarks/plant_scale.py DIR [--tags 5000] (writes DIR/scale.toml, scale.st)
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

KINDS = (("FT", "REAL", "m3/h"), ("TT", "REAL", "degC"), ("PT", "REAL", "bar"), ("LT", "REAL", "%"))
VALVE = "XV"
AREAS = 10
SETPOINTS = 8  # writable REALs, also the trend pens
TRENDED_PENS = 8


@dataclass(frozen=True)
class ScaleProject:
    project: Path
    hmi_config: Path
    names: list[str]  # every generated variable, upper-case as the tag map spells it
    writable: list[str]
    pens: list[str]


def names_for(tags: int) -> list[tuple[str, str]]:
    """(name, type) of `tags` variables: 4/5 analog REALs of four kinds, 1/5 valve BOOLs."""
    out: list[tuple[str, str]] = []
    per_area = -(-tags // AREAS)
    for i in range(tags):
        area, n = divmod(i, per_area)
        kind = i % 5
        if kind < len(KINDS):
            out.append((f"A{area + 1:02d}_{KINDS[kind][0]}_{n:04d}", "REAL"))
        else:
            out.append((f"A{area + 1:02d}_{VALVE}_{n:04d}", "BOOL"))
    return out


def program(variables: list[tuple[str, str]]) -> str:
    decls = [f"    {name} : {kind};" for name, kind in variables]
    decls += [f"    SP_{i:02d} : REAL;" for i in range(1, SETPOINTS + 1)]
    body = []
    for i, (name, kind) in enumerate(variables):
        if kind == "BOOL":
            body.append(f"{name} := NOT {name};")
        else:  # a ramp that wraps, each tag with its own step so no two read alike
            step = 0.01 * (1 + i % 97)
            body.append(f"{name} := {name} + {step:.2f};")
            body.append(f"IF {name} > 100.0 THEN {name} := 0.0; END_IF;")
    return "PROGRAM MAIN\nVAR\n" + "\n".join(decls) + "\nEND_VAR\n" + "\n".join(body) + "\nEND_PROGRAM\n"


def write(directory: Path, tags: int, tags_port: int, api_port: int, interval_ms: int = 20) -> ScaleProject:
    """The project (program, project file) and an HMI config whose set-points trend and are writable."""
    variables = names_for(tags)
    (directory / "scale.st").write_text(program(variables), encoding="utf-8")
    writable = [f"SP_{i:02d}" for i in range(1, SETPOINTS + 1)]
    quoted = ", ".join(f'"{w}"' for w in writable)
    project = directory / "scale.toml"
    project.write_text(
        f'programs = ["scale.st"]\n[task]\ninterval_ms = {interval_ms}\n'
        f"[tags]\nport = {tags_port}\nwritable = [{quoted}]\n[api]\nport = {api_port}\n",
        encoding="utf-8",
    )
    pens = [name.upper() for name, kind in variables if kind == "REAL"][:TRENDED_PENS]
    units = {k: u for k, _, u in KINDS}
    lines = ["[poll]\nplc_ms = 100\n"]
    for name in pens:
        lines.append(f'[display."{name}"]\nunit = "{units[name.split("_")[1]]}"\ntrend = true\n')
    for name in writable:
        lines.append(f'[display."{name}"]\ndescription = "set-point {name[3:]}"\nwrite = "operator"\n')
    config = directory / "scale-hmi.toml"
    config.write_text("\n".join(lines), encoding="utf-8")
    return ScaleProject(project, config, [n.upper() for n, _ in variables] + writable, writable, pens)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("directory", type=Path)
    parser.add_argument("--tags", type=int, default=5000)
    parser.add_argument("--tags-port", type=int, default=5502)
    parser.add_argument("--api-port", type=int, default=8000)
    args = parser.parse_args()
    made = write(args.directory, args.tags, args.tags_port, args.api_port)
    print(f"{made.project} ({len(made.names)} variables), HMI config {made.hmi_config}")


if __name__ == "__main__":
    main()
