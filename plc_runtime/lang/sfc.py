"""Sequential function charts (IEC 61131-3 sec. 6.7) lowered to Structured Text.

A chart becomes statements the checker and code generator already know, run once per scan (one
evolution per scan, as the standard's rules of evolution say):

1. every active step's block is called, so `S.T` is the time since its activation at this scan's
   clock;
2. each transition whose source steps are all active is evaluated, in priority order (lower first,
   then as written); one whose source step an earlier transition of the same step has taken is not
   (alternative divergence); the firing ones are kept in VAR_TEMP flags, on the steps' state as the
   scan found it;
3. the steps are cleared and set together from those flags (simultaneous divergence and
   convergence are the several targets and sources of one transition);
4. each action's control block (the standard's ACTION_CONTROL) is called with, per qualifier, the OR
   of the `X` of the steps that name it so; a Boolean variable used as an action gets its `Q`;
5. each ACTION's statements run while its `A` is TRUE (its `Q`, plus the final scan after `Q` falls
   and the pulses of P1 and P0), in the order the actions are declared.

The steps and actions are function-block instances of the two blocks below, declared under their
own names, so `S1.X`, `S1.T`, `A1.Q` and `A1.A` are read as any block's parameters are (the engine's
variable access, the live view, `plclab exec --print S1.X`); check/sfc.py keeps programs from
writing them. Neither is RETAIN, so a cold or a warm restart begins again at the initial step.
"""

from __future__ import annotations

from plc_runtime.lang import ast
from plc_runtime.lang.diagnostics import Span
from plc_runtime.lang.library import ScanClock
from plc_runtime.lang.model import Var
from plc_runtime.lang.parser import QUALIFIERS, TIMED_QUALIFIERS
from plc_runtime.lang.types import BOOL, TIME, FbT

__all__ = [
    "CHART_BLOCKS",
    "NAMESPACE",
    "QUALIFIERS",
    "TIMED_QUALIFIERS",
    "ActionControl",
    "StepBlock",
    "lower",
]


class StepBlock:
    """A step: `X` (active) and `T` (time since its activation, kept when it is left).

    The chart sets `X` and `ENTERED` (a transition into it fired this scan: T starts again from
    T#0s, also for a step that loops back to itself; the initial step is entered in the first
    scan); a call with `ENTERED` FALSE brings T to the scan clock. `ENTERED` stays TRUE for the
    rest of the scan: it is what P and P1 actions pulse on, once per activation.
    """

    __slots__ = ("ENTERED", "T", "X", "_clock", "_start")
    INITIAL = False

    def __init__(self, clock: ScanClock) -> None:
        self._clock = clock
        self.X = self.INITIAL
        self.T = 0
        self.ENTERED = False
        self._start: int | None = None

    def __call__(self) -> None:
        now = self._clock.now_us
        if self.X and self._start is None:  # the initial step's first scan
            self.ENTERED = True
        if self.ENTERED:
            self._start = now
            self.T = 0
        elif self.X and self._start is not None:
            self.T = now - self._start


class InitialStepBlock(StepBlock):
    """The initial step: active from the first scan."""

    __slots__ = ()
    INITIAL = True


class ActionControl:
    """The action control block of IEC 61131-3 (ACTION_CONTROL, 3rd edition, with the final scan).

    Inputs are the qualifiers (each the OR of the steps associating the action so) and each timed
    qualifier's duration `T_<qualifier>`; the flip-flops are reset dominant (RS) and the timers are
    on-delays of the scan clock, as the standard's figure draws them:

    Q = N or S-stored or (L and not L elapsed) or D elapsed or P's rising edge or SD (stored, then
    delayed) or DS (delayed, then stored) or (SL stored and not SL elapsed); R resets S, SD, DS, SL.
    A = Q, or the one scan after Q falls (the final scan; not after a P pulse, so a P action runs
    once), or P1, or P0's falling edge (run once, with Q FALSE). The chart gives P and P1 the
    `ENTERED` of their steps, a pulse of one scan per activation (also of a step that jumps back
    to itself, which the X it stays would not show).
    """

    __slots__ = (
        "N",
        "R",
        "S",
        "L",
        "D",
        "P",
        "P1",
        "P0",
        "SD",
        "DS",
        "SL",
        "T_L",
        "T_D",
        "T_SD",
        "T_DS",
        "T_SL",
        "Q",
        "A",
        "_clock",
        "_stored",
        "_since",
        "_p0",
        "_held",
        "_busy",
    )

    def __init__(self, clock: ScanClock) -> None:
        self._clock = clock
        self.N = self.R = self.S = self.L = self.D = self.P = self.P1 = self.P0 = False
        self.SD = self.DS = self.SL = False
        self.T_L = self.T_D = self.T_SD = self.T_DS = self.T_SL = 0
        self.Q = False
        self.A = False
        self._stored = {"S": False, "SD": False, "DS": False, "SL": False}
        self._since: dict[str, int | None] = {name: None for name in TIMED_QUALIFIERS}
        self._p0 = False  # P0 in the last scan
        self._held = False  # Q without P in the last scan: its fall is the final scan
        self._busy = False  # something stored or a timer running: the full update is needed

    def _elapsed(self, qualifier: str, on: bool) -> bool:
        """An on-delay of `T_<qualifier>` on `on`: TRUE once `on` has been TRUE that long."""
        if not on:
            self._since[qualifier] = None
            return False
        now = self._clock.now_us
        since = self._since[qualifier]
        if since is None:
            self._since[qualifier] = since = now
        return now - since >= getattr(self, f"T_{qualifier}")

    def _store(self, name: str, set_: bool) -> bool:
        value = (self._stored[name] or set_) and not self.R
        self._stored[name] = value
        return value

    def __call__(self) -> None:
        idle = not (self._busy or self.N or self.S or self.L or self.D or self.P or self.P1)
        if idle and not (self.SD or self.DS or self.SL or self.P0):  # most actions, most scans
            held = False
        else:
            stored = self._store("S", self.S)
            limited = self.L and not self._elapsed("L", self.L)
            delayed = self._elapsed("D", self.D)
            stored_delayed = self._elapsed("SD", self._store("SD", self.SD))
            delayed_stored = self._store("DS", self._elapsed("DS", self.DS))
            sl = self._store("SL", self.SL)
            stored_limited = sl and not self._elapsed("SL", sl)
            held = (
                self.N or stored or limited or delayed or stored_delayed or delayed_stored or stored_limited
            )
            self._busy = any(self._stored.values()) or any(t is not None for t in self._since.values())
        once = self.P1 or (self._p0 and not self.P0)
        final = self._held and not held
        self._p0, self._held = self.P0, held
        self.Q = held or self.P
        self.A = self.Q or final or once


STEP = FbT("SFC_STEP", {"X": BOOL, "T": TIME, "ENTERED": BOOL}, {}, {}, StepBlock)
INITIAL_STEP = FbT("SFC_INITIAL_STEP", dict(STEP.inputs), {}, {}, InitialStepBlock)
ACTION = FbT(
    "SFC_ACTION",
    {
        **{name: BOOL for name in QUALIFIERS},
        **{f"T_{name}": TIME for name in TIMED_QUALIFIERS},
        "Q": BOOL,
        "A": BOOL,
    },
    {},
    {},
    ActionControl,
)
PULSED = ("P", "P1")  # qualifiers whose input is the steps' activation, not their activity
# The blocks a chart is made of: never RETAIN, also inside a RETAIN function block instance.
CHART_BLOCKS = (StepBlock, InitialStepBlock, ActionControl)
# The names the generated module finds the blocks under (codegen.library_name of each type).
NAMESPACE = {f"lib_{t.name}": t.cls for t in (STEP, INITIAL_STEP, ACTION)}
# What the chart sets itself: a program reads these (`S1.X`, `A1.Q`) and writes none of them.
FLAGS = {"SFC_STEP": ("X", "T"), "SFC_INITIAL_STEP": ("X", "T"), "SFC_ACTION": ("Q", "A")}


def control_name(variable: str) -> str:
    """The control block of a Boolean variable used as an action (the variable holds its Q)."""
    return f"{variable}__ACTION"


def fired_name(index: int) -> str:
    """The VAR_TEMP flag of the index-th transition (as written, from 0): it fires this scan."""
    return f"SFC__FIRED{index}"


def chart_vars(sfc: ast.Sfc, bool_actions: list[str]) -> list[Var]:
    """The variables a chart declares: its steps, actions, named transitions and, as VAR_TEMP, the
    transitions' firing flags."""
    found = [
        Var(s.name, INITIAL_STEP if s.initial else STEP, "VAR", False, False, None, None, s.span)
        for s in sfc.steps
    ]
    found += [Var(a.name, ACTION, "VAR", False, False, None, None, a.span) for a in sfc.actions]
    found += [
        Var(control_name(name), ACTION, "VAR", False, False, None, None, sfc.span) for name in bool_actions
    ]
    for k, t in enumerate(sfc.transitions):
        if t.name is not None:
            found.append(Var(t.name, BOOL, "VAR_TEMP", False, False, None, None, t.span))
        found.append(Var(fired_name(k), BOOL, "VAR_TEMP", False, False, None, None, t.span))
    return found


def lower(sfc: ast.Sfc, bool_actions: list[str]) -> list[ast.Stmt]:
    """The statements one scan of a checked chart runs (module docstring, 1 to 5)."""
    body: list[ast.Stmt] = []
    for s in sfc.steps:  # only an active step has a time to bring up to date, or was entered
        tick = _call(s.span, s.name, [("ENTERED", _false(s.span))])
        body.append(ast.If(s.span, [(_flag(s.span, s.name, "X"), [tick])], []))
    order = sorted(range(len(sfc.transitions)), key=lambda k: (_priority(sfc.transitions[k]), k))
    for position, k in enumerate(order):
        t = sfc.transitions[k]
        earlier = [j for j in order[:position] if set(sfc.transitions[j].sources) & set(t.sources)]
        guard = _all([_flag(t.span, name, "X") for name in t.sources])
        if earlier:  # an earlier transition took a source step: this one does not fire
            taken = _any([fired_name(j) for j in earlier], t.span)
            guard = ast.Binary(t.span, "AND", guard, ast.Unary(t.span, "NOT", taken))
        fired = _name(t.span, fired_name(k))
        if t.condition is not None:
            body.append(ast.Assign(t.span, fired, ast.Binary(t.span, "AND", guard, t.condition)))
        else:
            assert t.name is not None  # the parser gives a body to a named transition only
            then = [*t.body, ast.Assign(t.span, fired, _name(t.span, t.name))]
            body.append(ast.If(t.span, [(guard, then)], []))
    for s in sfc.steps:
        sets = [fired_name(k) for k, t in enumerate(sfc.transitions) if s.name in t.targets]
        clears = [fired_name(k) for k, t in enumerate(sfc.transitions) if s.name in t.sources]
        if not sets and not clears:
            continue
        active: ast.Expr = _flag(s.span, s.name, "X")
        if clears:
            active = ast.Binary(s.span, "AND", active, ast.Unary(s.span, "NOT", _any(clears, s.span)))
        args: list[tuple[str, ast.Expr]] = []
        if sets:
            active = ast.Binary(s.span, "OR", active, _any(sets, s.span))
            entered = ast.Binary(s.span, "OR", _flag(s.span, s.name, "ENTERED"), _any(sets, s.span))
            args.append(("ENTERED", entered))
        body.append(_call(s.span, s.name, [("X", active), *args]))
    for a in sfc.actions:
        body.append(_call(a.span, a.name, _control_inputs(sfc, a.name)))
    for variable in bool_actions:
        control = control_name(variable)
        body.append(_call(sfc.span, control, _control_inputs(sfc, variable)))
        body.append(ast.Assign(sfc.span, _name(sfc.span, variable), _flag(sfc.span, control, "Q")))
    for a in sfc.actions:
        body.append(ast.If(a.span, [(_flag(a.span, a.name, "A"), list(a.body))], []))
    return body


def _control_inputs(sfc: ast.Sfc, action: str) -> list[tuple[str, ast.Expr]]:
    """Per qualifier the action is associated with: the OR of those steps' X, and its duration."""
    steps: dict[str, list[ast.Expr]] = {}
    durations: dict[str, ast.Expr] = {}
    for s in sfc.steps:
        for assoc in s.actions:
            if assoc.action == action:
                flag = "ENTERED" if assoc.qualifier in PULSED else "X"
                steps.setdefault(assoc.qualifier, []).append(_flag(assoc.span, s.name, flag))
                if assoc.duration is not None:
                    durations.setdefault(assoc.qualifier, assoc.duration)
    args = [(q, _or(flags)) for q, flags in steps.items()]
    return args + [(f"T_{q}", d) for q, d in durations.items()]


def _priority(t: ast.Transition) -> int:
    return t.priority if t.priority is not None else 0


def _name(span: Span, name: str) -> ast.Name:
    return ast.Name(span, name)


def _false(span: Span) -> ast.Literal:
    return ast.Literal(span, False, "BOOL")


def _flag(span: Span, block: str, flag: str) -> ast.Member:
    return ast.Member(span, _name(span, block), flag)


def _call(span: Span, block: str, args: list[tuple[str, ast.Expr]]) -> ast.CallStmt:
    call = ast.Call(span, _name(span, block), [ast.Arg(n, v, False, span) for n, v in args])
    return ast.CallStmt(span, call)


def _balanced(op: str, items: list[ast.Expr]) -> ast.Expr:
    """`a op b op c ...` as a balanced tree: a step entered from a hundred transitions nests seven
    deep, not a hundred (Python's compiler refuses 200 nested parentheses)."""
    if len(items) == 1:
        return items[0]
    half = len(items) // 2
    return ast.Binary(items[0].span, op, _balanced(op, items[:half]), _balanced(op, items[half:]))


def _or(items: list[ast.Expr]) -> ast.Expr:
    return _balanced("OR", items)


def _any(flags: list[str], span: Span) -> ast.Expr:
    return _or([_name(span, f) for f in flags])


def _all(items: list[ast.Expr]) -> ast.Expr:
    return _balanced("AND", items)
