"""Every block of the standard library is callable from ST with its IEC parameter names."""

from __future__ import annotations

import pytest

from plc_runtime.lang.values import format_date
from plc_runtime.stdlib import LIBRARY

from .conftest import instance, program


def _literal(param) -> str:
    if param.type == "BOOL":
        return "TRUE" if param.default else "FALSE"
    if param.type in ("TIME", "LTIME"):
        return f"T#{int(param.default)}us"
    if param.type == "STRING":
        return repr(param.default)
    if param.type == "DT":
        return format_date("DT", int(param.default))
    return repr(param.default) if param.type in ("REAL", "LREAL") else str(int(param.default))


@pytest.mark.parametrize("name", sorted(LIBRARY))
def test_each_block_is_declared_called_formally_and_read(name):
    cls = LIBRARY[name]
    # ST has no array literal outside declarations: array inputs keep their initial value.
    scalars = [p for p in cls.INPUTS if not p.type.startswith("ARRAY")]
    inputs = ", ".join(f"{p.name} := {_literal(p)}" for p in scalars)
    outputs = ", ".join(f"{p.name} => o_{p.name}" for p in cls.OUTPUTS)
    decls = f"b : {name};\n" + "\n".join(f"o_{p.name} : {p.type};" for p in cls.OUTPUTS)
    args = ", ".join(a for a in (inputs, outputs) if a)
    plc = instance(program(f"b({args});\nb();", decls))
    plc.scan(0)
    plc.scan(1000)
    for p in cls.OUTPUTS:
        assert plc.read(f"o_{p.name}") == plc.read(f"b.{p.name}")


def test_ctd_ctud_and_f_trig_sequences():
    body = (
        "d(CD := pulse, LD := load, PV := 2); u(CU := pulse, CD := FALSE, R := FALSE, LD := FALSE, PV := 2);"
    )
    body += " f(CLK := pulse); falls := falls + BOOL_TO_INT(f.Q);"
    plc = instance(program(body, "d : CTD; u : CTUD; f : F_TRIG; pulse, load : BOOL; falls : INT;"))
    plc.write("load", True)
    plc.scan(0)
    plc.write("load", False)
    assert plc.read("d.CV") == 2
    for k, level in enumerate([True, False, True, False, True, False]):
        plc.write("pulse", level)
        plc.scan(k + 1)
    assert plc.read("d.CV") == -1 and plc.read("d.Q") is True  # CTD counts on below 0
    # F_TRIG's M starts TRUE: the first call with CLK = FALSE is no falling edge.
    assert plc.read("u.CV") == 3 and plc.read("u.QU") is True and plc.read("falls") == 3


def test_integral_of_a_constant_on_a_fixed_cycle():
    plc = instance(
        program("i(RUN := TRUE, XIN := 2.0, CYCLE := T#10ms); y := i.XOUT;", "i : INTEGRAL; y : REAL;")
    )
    for k in range(100):
        plc.scan(k * 10_000)
    assert plc.read("y") == pytest.approx(2.0, rel=1e-5)
