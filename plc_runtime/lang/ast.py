"""The abstract syntax tree every front end produces (ST today; ladder and PLCopen XML later).

Nodes are plain dataclasses with a `span`. Names are stored upper-case (IEC identifiers are
case-insensitive). The checker fills `ty` on expressions and `ref` on names and calls (what each resolves to,
check/resolved.py); nothing else mutates.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from plc_runtime.lang.diagnostics import Span
from plc_runtime.lang.types import UNCHECKED, Type

if TYPE_CHECKING:
    from plc_runtime.lang.check.resolved import Ref

# ---- types as written -------------------------------------------------------------------------


@dataclass
class NamedType:
    name: str
    span: Span


@dataclass
class StringType:
    length: Expr | None
    span: Span
    name: str = "STRING"


@dataclass
class ArrayType:
    ranges: list[tuple[Expr, Expr]]
    element: TypeSpec
    span: Span


@dataclass
class SubrangeType:
    base: NamedType
    low: Expr
    high: Expr
    span: Span


@dataclass
class EnumType:
    values: list[tuple[str, Expr | None]]
    span: Span


@dataclass
class StructType:
    fields: list[VarDecl]
    span: Span


TypeSpec = NamedType | StringType | ArrayType | SubrangeType | EnumType | StructType

# ---- expressions ------------------------------------------------------------------------------


@dataclass
class Expr:
    span: Span
    ty: Type = field(default=UNCHECKED, init=False, repr=False, compare=False)
    ref: Ref | None = field(default=None, init=False, repr=False, compare=False)


@dataclass
class Literal(Expr):
    """A constant; `type_name` is the IEC type when written typed (`INT#5`) or implied (TIME, BOOL)."""

    value: bool | int | float | str
    type_name: str | None = None


@dataclass
class Name(Expr):
    """`name` is canonical (upper case); `spelling` is as written, for messages."""

    name: str
    spelling: str = ""

    def __post_init__(self) -> None:
        self.spelling = self.spelling or self.name


@dataclass
class Member(Expr):
    base: Expr
    name: str


@dataclass
class Index(Expr):
    base: Expr
    indices: list[Expr]


@dataclass
class Unary(Expr):
    op: str  # "-", "+", "NOT"
    operand: Expr


@dataclass
class Binary(Expr):
    op: str  # "+", "-", "*", "/", "MOD", "**", "=", "<>", "<", ">", "<=", ">=", "AND", "OR", "XOR"
    left: Expr
    right: Expr


@dataclass
class Arg:
    """One call argument: `name := value`, `name => target` (output), or positional (name None)."""

    name: str | None
    value: Expr
    output: bool
    span: Span


@dataclass
class Call(Expr):
    """A function call in an expression, or an FB instance invoked as a statement."""

    callee: Expr
    args: list[Arg]


@dataclass
class EnumValue(Expr):
    """`Color#Red`: a qualified enumeration value."""

    type_name: str
    name: str


# ---- statements -------------------------------------------------------------------------------


@dataclass
class Stmt:
    span: Span


@dataclass
class Assign(Stmt):
    target: Expr
    value: Expr


@dataclass
class CallStmt(Stmt):
    call: Call


@dataclass
class If(Stmt):
    branches: list[tuple[Expr, list[Stmt]]]
    orelse: list[Stmt]


@dataclass
class CaseLabel:
    low: Expr
    high: Expr | None  # a range `low..high`


@dataclass
class Case(Stmt):
    selector: Expr
    branches: list[tuple[list[CaseLabel], list[Stmt]]]
    orelse: list[Stmt]


@dataclass
class For(Stmt):
    var: Name
    start: Expr
    stop: Expr
    step: Expr | None
    body: list[Stmt]


@dataclass
class While(Stmt):
    cond: Expr
    body: list[Stmt]


@dataclass
class Repeat(Stmt):
    body: list[Stmt]
    cond: Expr


@dataclass
class Exit(Stmt):
    pass


@dataclass
class Continue(Stmt):
    pass


@dataclass
class Return(Stmt):
    pass


@dataclass
class Empty(Stmt):
    pass


# ---- declarations -----------------------------------------------------------------------------


@dataclass
class ArrayInit:
    """`[1, 2, 3(0)]`: items with repeat counts."""

    items: list[tuple[int, Initializer | None]]  # None: `3()`, the type's default
    span: Span


@dataclass
class StructInit:
    """`(x := 1.0, y := 2.0)`."""

    fields: list[tuple[str, Initializer, Span]]
    span: Span


Initializer = Expr | ArrayInit | StructInit


@dataclass
class VarDecl:
    name: str
    type: TypeSpec
    init: Initializer | None
    location: str | None
    span: Span
    spelling: str = ""
    symbol: str | None = None  # {attribute 'symbol' := ...}: "read" or "readwrite" over Modbus

    def __post_init__(self) -> None:
        self.spelling = self.spelling or self.name


@dataclass
class VarSection:
    """kind: VAR, VAR_INPUT, VAR_OUTPUT, VAR_IN_OUT, VAR_TEMP, VAR_GLOBAL, VAR_EXTERNAL."""

    kind: str
    retain: bool
    constant: bool
    decls: list[VarDecl]
    span: Span


# ---- sequential function charts (IEC 61131-3 sec. 6.7; textual form as in its annex B) -------------


@dataclass
class ActionAssociation:
    """One line of a step's action block: `ACTION_NAME(qualifier[, duration][, indicator])`.

    qualifier: N, R, S, L, D, P, P0, P1, SD, DS or SL; `duration` is the TIME of L, D, SD, DS and SL.
    """

    action: str
    qualifier: str
    duration: Expr | None
    indicator: str | None
    span: Span


@dataclass
class Step:
    """A step; its flags are read in the program as `NAME.X` (active) and `NAME.T` (time active)."""

    name: str
    initial: bool
    actions: list[ActionAssociation]
    span: Span


@dataclass
class Transition:
    """`TRANSITION [name] [(PRIORITY := n)] FROM sources TO targets := condition; END_TRANSITION`.

    Several sources make a simultaneous convergence, several targets a simultaneous divergence; several
    transitions from one step make an alternative divergence, taken in `priority` order (lower first),
    then in the order written. A named transition's condition may be statements assigning its name
    (`body`), in which case `condition` is None.
    """

    name: str | None
    sources: list[str]
    targets: list[str]
    priority: int | None
    condition: Expr | None
    body: list[Stmt]
    span: Span


@dataclass
class Action:
    """`ACTION name: statements END_ACTION`; its flags are `NAME.Q` (running) and `NAME.A` (active)."""

    name: str
    body: list[Stmt]
    span: Span


@dataclass
class Sfc:
    """A POU's SFC body: steps, transitions and actions as declared (a chart has one initial step)."""

    steps: list[Step]
    transitions: list[Transition]
    actions: list[Action]
    span: Span
    # where a graphical editor drew each element, (x, y, width, height) as PLCopen XML gives them:
    # "step NAME", "actions NAME" (its action block), "transition K" (K its index), "jump K NAME";
    # empty for the textual form
    layout: dict[str, tuple[float, float, float, float]] = field(
        default_factory=dict, compare=False, repr=False
    )


@dataclass
class Pou:
    """kind: PROGRAM, FUNCTION_BLOCK or FUNCTION (with `return_type`).

    A POU written in SFC has `sfc` set; `body` then holds the statements written outside the chart
    (none in the textual form) which run before it.
    """

    kind: str
    name: str
    return_type: TypeSpec | None
    sections: list[VarSection]
    body: list[Stmt]
    span: Span
    sfc: Sfc | None = None


@dataclass
class TypeDecl:
    name: str
    type: TypeSpec
    init: Initializer | None
    span: Span


@dataclass
class Task:
    name: str
    interval: Expr | None
    priority: Expr | None
    single: Expr | None
    span: Span


@dataclass
class ProgramInstance:
    name: str
    task: str | None
    type_name: str
    args: list[Arg]
    retain: bool
    span: Span


@dataclass
class Resource:
    name: str
    on: str | None
    globals: list[VarSection]
    tasks: list[Task]
    programs: list[ProgramInstance]
    span: Span


@dataclass
class Configuration:
    name: str
    globals: list[VarSection]
    resources: list[Resource]
    span: Span


@dataclass
class Unit:
    """One source file."""

    path: str
    pous: list[Pou] = field(default_factory=list)
    types: list[TypeDecl] = field(default_factory=list)
    configurations: list[Configuration] = field(default_factory=list)
