"""CONFIGURATION / RESOURCE / TASK, program instances WITH tasks, VAR_GLOBAL shared by VAR_EXTERNAL."""

from __future__ import annotations

import pytest

from plc_runtime.lang.model import Location
from plc_runtime.loader import UnknownVariable

from .conftest import errors, instance

SOURCE = """
PROGRAM PRODUCER
VAR_EXTERNAL shared : INT; END_VAR
VAR_EXTERNAL CONSTANT limit : INT; END_VAR
VAR n : INT; END_VAR
n := n + 1;
shared := n * 10;
END_PROGRAM

PROGRAM CONSUMER
VAR_EXTERNAL shared : INT; END_VAR
VAR seen : INT; out AT %QW3 : INT; END_VAR
seen := shared;
out := seen + 1;
END_PROGRAM

CONFIGURATION PLANT
VAR_GLOBAL
    shared : INT;
    start AT %IX0.2 : BOOL;
END_VAR
VAR_GLOBAL CONSTANT limit : INT := 99; END_VAR
VAR_GLOBAL RETAIN total : DINT := 7; END_VAR
RESOURCE CPU ON PLC
    TASK fast (INTERVAL := T#1ms, PRIORITY := 0);
    TASK slow (INTERVAL := T#20ms, PRIORITY := 2);
    PROGRAM cons WITH slow : CONSUMER;
    PROGRAM prod WITH fast : PRODUCER;
END_RESOURCE
END_CONFIGURATION
"""


def test_tasks_and_program_instances_are_exposed():
    plc = instance(SOURCE)
    assert [(t.name, t.interval_us, t.priority, t.resource) for t in plc.tasks] == [
        ("FAST", 1000, 0, "CPU"),
        ("SLOW", 20_000, 2, "CPU"),
    ]
    assert plc.program_tasks == {"PROD": "FAST", "CONS": "SLOW"}


def test_globals_are_shared_and_programs_run_in_priority_order():
    plc = instance(SOURCE)
    plc.scan(0)
    assert plc.read("shared") == 10 and plc.read("cons.seen") == 10 and plc.read("cons.out") == 11
    plc.scan(1000, task="fast")
    assert plc.read("shared") == 20 and plc.read("cons.seen") == 10
    plc.write("shared", 5)
    plc.scan(2000, task="slow")
    assert plc.read("cons.seen") == 5 and plc.read("prod.n") == 2


def test_variable_enumeration_of_a_configuration():
    entries = {e.path: e for e in instance(SOURCE).variables()}
    assert entries["START"].location == Location("I", "X", (0, 2))
    assert entries["LIMIT"].constant and entries["LIMIT"].access == "constant"
    assert entries["TOTAL"].retain and entries["TOTAL"].type == "DINT"
    assert entries["CONS.OUT"].location == Location("Q", "W", (3,))
    assert "PROD.SHARED" not in entries  # VAR_EXTERNAL is the global itself


def test_program_instance_names_are_not_variables():
    plc = instance(SOURCE)
    with pytest.raises(UnknownVariable, match="program instance"):
        plc.read("cons")
    with pytest.raises(UnknownVariable, match="no variable"):
        plc.read("nothing")


def test_a_program_with_externals_runs_alone_too():
    plc = instance(SOURCE, "PRODUCER")
    plc.scan(0)
    assert plc.read("shared") == 10 and plc.read("n") == 1


GLOBAL_INITS = """
PROGRAM READER
VAR_EXTERNAL a : INT; b : INT; kept : DINT; END_VAR
VAR_EXTERNAL CONSTANT k : INT; END_VAR
VAR seen_a, seen_b, seen_k : INT; END_VAR
seen_a := a; seen_b := b; seen_k := k; kept := kept + 1;
END_PROGRAM
CONFIGURATION C
VAR_GLOBAL a : INT := 10; END_VAR
VAR_GLOBAL CONSTANT k : INT := 7; END_VAR
VAR_GLOBAL RETAIN kept : DINT := 100; END_VAR
RESOURCE R ON PLC
    VAR_GLOBAL b : INT := 20; END_VAR
    TASK t (INTERVAL := T#10ms);
    PROGRAM p WITH t : READER;
END_RESOURCE
END_CONFIGURATION
"""


@pytest.mark.parametrize(("name", "prefix"), [("C", "p."), ("READER", "")])
def test_global_initial_values_reach_the_program_in_the_configuration_and_run_alone(name, prefix):
    """A program run on its own reads its VAR_EXTERNALs' initial values from the configuration."""
    plc = instance(GLOBAL_INITS, name)
    plc.scan(0)
    seen = [plc.read(f"{prefix}seen_{v}") for v in "abk"]
    assert seen == [10, 20, 7] and plc.read("kept") == 101
    assert {e.path: e.retain for e in plc.variables()}["KEPT"]


def test_configuration_errors():
    bad = SOURCE.replace("WITH slow : CONSUMER", "WITH medium : CONSUMER").replace(
        "shared : INT;\n    start", "shared : DINT;\n    start"
    )
    msgs = "\n".join(errors(bad))
    assert "task 'MEDIUM', which is not declared" in msgs
    assert "VAR_EXTERNAL 'SHARED' is INT but the VAR_GLOBAL is DINT" in msgs


def test_external_without_global_and_unknown_program_type():
    src = SOURCE.replace("VAR_GLOBAL CONSTANT limit : INT := 99; END_VAR", "").replace(
        "PROGRAM cons WITH slow : CONSUMER;", "PROGRAM cons WITH slow : NOPE;"
    )
    msgs = "\n".join(errors(src))
    assert "VAR_EXTERNAL 'LIMIT' of PRODUCER has no VAR_GLOBAL" in msgs
    assert "'NOPE' is not declared, expected a PROGRAM" in msgs


def test_writing_a_constant_global_through_external_is_rejected():
    src = SOURCE.replace("shared := n * 10;", "shared := n * 10; limit := 1;")
    assert any("CONSTANT" in m for m in errors(src))


def test_tasks_need_a_positive_time_interval():
    src = SOURCE.replace("INTERVAL := T#20ms", "INTERVAL := 20")
    assert any("INTERVAL must be a positive TIME" in m for m in errors(src))


def test_tasks_and_programs_without_a_resource():
    src = (
        SOURCE.split("CONFIGURATION")[0]
        + """
CONFIGURATION FLAT
VAR_GLOBAL shared : INT; END_VAR
VAR_GLOBAL CONSTANT limit : INT := 1; END_VAR
TASK main (INTERVAL := T#5ms);
PROGRAM p WITH main : PRODUCER;
END_CONFIGURATION
"""
    )
    plc = instance(src)
    plc.scan(0)
    assert [(t.name, t.interval_us, t.priority) for t in plc.tasks] == [("MAIN", 5000, 0)]
    assert plc.program_tasks == {"P": "MAIN"} and plc.read("shared") == 10


def test_externals_of_a_function_block_reach_the_global():
    src = """
FUNCTION_BLOCK BUMP
VAR_EXTERNAL hits : DINT; END_VAR
hits := hits + 1;
END_FUNCTION_BLOCK
PROGRAM USER
VAR b : BUMP; END_VAR
b(); b();
END_PROGRAM
CONFIGURATION C
VAR_GLOBAL hits : DINT; END_VAR
TASK t (INTERVAL := T#10ms);
PROGRAM u WITH t : USER;
END_CONFIGURATION
"""
    plc = instance(src)
    plc.scan(0)
    assert plc.read("hits") == 2
    alone = instance(src, "USER")
    alone.scan(0)
    assert alone.read("hits") == 2
    msgs = errors(src.replace("VAR_GLOBAL hits : DINT; END_VAR", "VAR_GLOBAL other : DINT; END_VAR"))
    assert any("VAR_EXTERNAL 'HITS' of USER has no VAR_GLOBAL" in m for m in msgs)
