"""`plclab grade EXERCISE SUBMISSIONS_DIR`: every trainee's program through the exercise, in parallel.

SUBMISSIONS_DIR holds one submission per file (.st, .ld or PLCopen .xml; the stem is the trainee's
name) or per sub-folder (its name; every such file in it). A submitted file named like one of the
project's programs replaces it; the others replace the project's last program (its main one, after
the libraries it uses). Each submission is compiled and run in lockstep through the exercise's
scenario in a process of the pool `plclab sim --sweep` uses (commands/sweep.py), graded by the
exercise's [[check]] criteria. A submission that does not compile, names a variable the scenario
needs under another name, or faults, gets its message in the table and the batch goes on.

Exit codes: 0 the batch ran (whatever the grades); 2 a usage error (the exercise, its project, the
folder, --jobs), one sentence on stderr.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import html
import io
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from plc_runtime.commands.runtime_sim import play
from plc_runtime.commands.sweep import run_pool
from plc_runtime.engine.runtime import State
from plc_runtime.io.setup import CompiledProgram
from plc_runtime.lang.diagnostics import CompileError
from plc_runtime.loader import load_sources, read_sources
from plc_runtime.project import Project, ProjectError, load_project
from plc_runtime.sim_events import Events, EventsError, Exercise, load_events

SUFFIXES = (".st", ".ld", ".xml")
MAX_POINTS = 400  # samples per trajectory in index.html
MAX_MESSAGES = 3  # compile errors quoted per submission


@dataclass(frozen=True)
class Submission:
    trainee: str
    files: tuple[Path, ...]


@dataclass(frozen=True)
class GradeJob:
    submission: Submission
    project: Project  # the exercise's project with the submission's programs
    script: Events
    base: Path  # the submissions folder, to shorten the paths in messages


@dataclass
class Graded:
    trainee: str
    state: str  # RUN, STOP, FAULT, or "" when it did not run
    values: list[float | None]  # one per check, in the exercise's order
    passes: list[bool]
    error: str
    traces: dict[str, list[tuple[float, float]]]  # the exercise's traced signals, thinned

    @property
    def passed(self) -> int:
        return sum(self.passes)


def register(subparsers: argparse._SubParsersAction) -> None:
    grade = subparsers.add_parser(
        "grade",
        help="run every trainee's program through an exercise's lockstep scenario and grade it",
        description="Each .st, .ld or PLCopen .xml file (or sub-folder of them) in SUBMISSIONS_DIR replaces "
        "the exercise project's program and is run through the exercise in lockstep, graded by its "
        "[[check]] criteria (docs/exercises.md). Exit 0 when the batch ran, 2 on a usage error.",
    )
    grade.add_argument("exercise", type=Path, metavar="EXERCISE", help="exercise file (.toml)")
    grade.add_argument(
        "submissions", type=Path, metavar="SUBMISSIONS_DIR", help="one program per file or sub-folder"
    )
    grade.add_argument(
        "--jobs", type=int, default=1, metavar="N", help="submissions run at a time, one process each (1)"
    )
    grade.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="write results.csv and index.html there (default: CSV on stdout)",
    )
    grade.set_defaults(handler=run_grade)


def run_grade(args: argparse.Namespace) -> int:
    try:
        script = load_events(args.exercise)
        exercise = script.exercise
        if exercise is None:
            raise EventsError(f"{args.exercise}: not an exercise (no [exercise] table, docs/exercises.md)")
        project = load_project(exercise.project)
        if args.jobs < 1:
            raise EventsError(f"--jobs: needs 1 or more processes, not {args.jobs}")
        submissions = find_submissions(args.submissions)
    except (EventsError, ProjectError) as err:
        print(err, file=sys.stderr)
        return 2
    jobs = [GradeJob(s, with_programs(project, s.files), script, args.submissions) for s in submissions]
    graded = run_pool(grade_one, jobs, args.jobs)
    table = results_csv(exercise, graded)
    if args.out is None:
        sys.stdout.write(table)
    else:
        try:
            args.out.mkdir(parents=True, exist_ok=True)
            (args.out / "results.csv").write_text(table, encoding="utf-8")
            (args.out / "index.html").write_text(results_html(exercise, graded), encoding="utf-8")
        except OSError as exc:
            print(f"plclab grade: cannot write {args.out}: {exc.strerror or exc}", file=sys.stderr)
            return 2
    failed = sum(1 for g in graded if g.error)
    print(
        f"grade: {len(graded)} submissions of {exercise.title}; {failed} with an error"
        + (f"; {args.out / 'results.csv'}, {args.out / 'index.html'}" if args.out else ""),
        file=sys.stderr,
    )
    return 0


def find_submissions(folder: Path) -> list[Submission]:
    """One submission per program file or sub-folder, by trainee name; EventsError when there are none."""
    if not folder.is_dir():
        raise EventsError(f"{folder}: not a folder of submissions")
    found: dict[str, Submission] = {}
    for entry in sorted(folder.iterdir()):
        if entry.is_dir():
            files = tuple(sorted(p for p in entry.iterdir() if p.is_file() and p.suffix.lower() in SUFFIXES))
            name = entry.name
        elif entry.suffix.lower() in SUFFIXES:
            files, name = (entry,), entry.stem
        else:
            continue
        found[name if name not in found else entry.name] = Submission(name, files)
    if not found:
        raise EventsError(
            f"{folder}: no submissions (a .st, .ld or .xml file, or a folder of them, per trainee)"
        )
    return [dataclasses.replace(s, trainee=key) for key, s in found.items()]


def with_programs(project: Project, files: tuple[Path, ...]) -> Project:
    """The project with the submitted files in place of its programs: by file name, the rest for the last."""
    by_name = {f.name: f for f in files}
    programs = [by_name.pop(p.name, p) for p in project.programs]
    if by_name:
        last = project.programs[-1]
        programs = [p for p in programs if p != last] + list(by_name.values())
    return dataclasses.replace(project, programs=tuple(programs))


def grade_one(job: GradeJob) -> Graded:
    """One submission compiled, run and graded; every problem becomes the row's error message."""
    exercise = job.script.exercise
    assert exercise is not None  # run_grade checked it
    trainee, n = job.submission.trainee, len(exercise.checks)
    if not job.submission.files:
        return Graded(trainee, "", [None] * n, [False] * n, f"{trainee}: no .st, .ld or .xml file", {})
    try:
        sources = read_sources(job.project.programs)
        compiled = CompiledProgram(sources, load_sources(sources))
        run = play(job.project, job.script, exercise.duration_s, exercise.plant, [], compiled)
    except CompileError as err:
        errors = [d for d in err.diagnostics if d.severity == "error"] or err.diagnostics
        text = "; ".join(f"{d.path}:{d.line}:{d.col}: {d.message}" for d in errors[:MAX_MESSAGES])
        more = f" (and {len(errors) - MAX_MESSAGES} more)" if len(errors) > MAX_MESSAGES else ""
        return Graded(trainee, "", [None] * n, [False] * n, _short(text + more, job.base), {})
    except (EventsError, ProjectError) as err:
        return Graded(trainee, "", [None] * n, [False] * n, _short(str(err), job.base), {})
    except Exception as exc:  # one submission never stops the batch
        message = f"{trainee}: could not be run ({type(exc).__name__}: {exc})"
        return Graded(trainee, "", [None] * n, [False] * n, message, {})
    error = _short(run.fault, job.base) if run.fault else ""
    if not error and run.state is not State.RUN:
        error = f"the PLC ended in {run.state.value}"
    return Graded(trainee, run.state.value, [r.value for r in run.results], [r.passed for r in run.results],
                  error, _traces(exercise, run.header, run.rows))  # fmt: skip


def _short(text: str, base: Path) -> str:
    """Paths inside the submissions folder named from it (alice/pid.st:3:7 rather than /home/...)."""
    return text.replace(f"{base}/", "").replace(f"{base.resolve()}/", "")


def _traces(exercise: Exercise, header: list[str], rows: list[tuple]) -> dict[str, list[tuple[float, float]]]:
    step = max(1, math.ceil(len(rows) / MAX_POINTS))
    out: dict[str, list[tuple[float, float]]] = {}
    for name in exercise.trace or exercise.signals():
        i = header.index(name)
        if all(isinstance(r[i], int | float) for r in rows):
            out[name] = [(float(r[0]), float(r[i])) for r in rows[::step]]
    return out


def results_csv(exercise: Exercise, graded: list[Graded]) -> str:
    """trainee, state, each criterion's value and pass, passed, total, error."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    names = [c.name for c in exercise.checks]
    writer.writerow(
        ["trainee", "state", *(f"{n}{s}" for n in names for s in ("", "_pass")), "passed", "total", "error"]
    )
    for g in graded:
        cells: list[Any] = []
        for value, ok in zip(g.values, g.passes, strict=True):
            cells += ["" if value is None else f"{value:.6g}", int(ok)]
        writer.writerow([g.trainee, g.state, *cells, g.passed, len(names), g.error])
    return out.getvalue()


def results_html(exercise: Exercise, graded: list[Graded]) -> str:
    """One self-contained page: the criteria, then one row per trainee with their trajectories as SVG."""
    e = html.escape
    criteria = "".join(
        f"<tr><td><code>{e(c.name)}</code></td><td>{e(c.description)}</td><td>{e(str(c))}</td>"
        f"<td>{e(c.bounds())}</td></tr>"
        for c in exercise.checks
    )
    head = "".join(f"<th><code>{e(c.name)}</code></th>" for c in exercise.checks)
    rows = []
    for g in graded:
        cells = "".join(
            f'<td class="{"pass" if ok else "fail"}">{"-" if v is None else f"{v:.4g}"} '
            f"{'&#10003;' if ok else '&#10007;'}</td>"
            for v, ok in zip(g.values, g.passes, strict=True)
        )
        plots = "".join(_svg(name, points) for name, points in g.traces.items())
        rows.append(
            f"<tr><th>{e(g.trainee)}</th><td>{g.passed}/{len(exercise.checks)}</td>{cells}"
            f'<td class="error">{e(g.error)}</td></tr>'
            f'<tr class="plots"><td colspan="{len(exercise.checks) + 3}">{plots}</td></tr>'
        )
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(exercise.title)}: grades</title>
<style>
body {{ font: 14px sans-serif; margin: 1em; }} table {{ border-collapse: collapse; }}
td, th {{ border: 1px solid #ccc; padding: 2px 6px; vertical-align: top; text-align: left; }}
.pass {{ background: #e6f4e6; }} .fail {{ background: #fbe3e3; }} .error {{ color: #a00; }}
svg {{ margin: 2px 8px 2px 0; background: #fafafa; }} .plots td {{ border-top: none; }}
</style></head><body>
<h1>{e(exercise.title)}</h1>
<p>Project <code>{e(exercise.project.name)}</code>, {exercise.duration_s:g} s of simulated time,
{len(graded)} submissions.</p>
<h2>Criteria</h2>
<table><tr><th>name</th><th>what the source says</th><th>measured</th><th>passes within</th></tr>
{criteria}</table>
<h2>Trainees</h2>
<table><tr><th>trainee</th><th>passed</th>{head}<th>error</th></tr>
{"".join(rows)}
</table></body></html>
"""


def _svg(name: str, points: list[tuple[float, float]], width: int = 420, height: int = 70) -> str:
    """One signal against time as an inline SVG polyline, its range written beside its name."""
    if not points:
        return ""
    t0, t1 = points[0][0], points[-1][0]
    lo, hi = min(v for _, v in points), max(v for _, v in points)
    span_t, span_v = (t1 - t0) or 1.0, (hi - lo) or 1.0
    top, bottom = 14, height - 4
    xy = " ".join(
        f"{(t - t0) / span_t * (width - 4) + 2:.1f},{bottom - (v - lo) / span_v * (bottom - top):.1f}"
        for t, v in points
    )
    label = html.escape(f"{name}: {lo:.4g}..{hi:.4g} over {t0:g}..{t1:g} s")
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" role="img" '
        f'aria-label="{label}"><text x="2" y="11" font-size="10">{label}</text>'
        f'<polyline fill="none" stroke="#1f5fbf" stroke-width="1" points="{xy}"/></svg>'
    )
