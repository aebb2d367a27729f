"""The four Modbus tables and their function codes, named once for the whole runtime.

Outside, each table is spelled two ways, and both stay as they are: the tag map's CSV and JSON
exports (and the HMI's tag lists) say `coil`, `discrete_input`, `input_register`,
`holding_register`, the value of a `Table`; the project file's `[[devices.map]] table` says
`coils`, `discrete_inputs`, `input_registers`, `holding_registers`, its `plural`. The function
codes are the Modbus Application Protocol's (v1.1b3, section 6). modbus_server, plant_sim and
hmi_web import nothing of plc_runtime; tests/test_copies.py keeps their own spellings in step
with these.
"""

from __future__ import annotations

from enum import StrEnum


class Table(StrEnum):
    """A Modbus table, valued as the tag map's exports spell it."""

    COIL = "coil"
    DISCRETE_INPUT = "discrete_input"
    INPUT_REGISTER = "input_register"
    HOLDING_REGISTER = "holding_register"

    @property
    def bits(self) -> bool:
        return self in (Table.COIL, Table.DISCRETE_INPUT)

    @property
    def writable(self) -> bool:
        return self in WRITE_FUNCTIONS

    @property
    def plural(self) -> str:
        """The project file's spelling, e.g. `coils`."""
        return f"{self.value}s"

    @classmethod
    def named(cls, plural: str) -> Table:
        """The table a project file names (`coils`, ...); ValueError for any other name."""
        for table in cls:
            if table.plural == plural:
                return table
        raise ValueError(plural)


# The function code that reads each table, and those that write one and many entries of a writable one.
READ_FUNCTIONS = {Table.COIL: 1, Table.DISCRETE_INPUT: 2, Table.HOLDING_REGISTER: 3, Table.INPUT_REGISTER: 4}
WRITE_FUNCTIONS = {Table.COIL: (5, 15), Table.HOLDING_REGISTER: (6, 16)}
READ_TABLES = {code: table for table, code in READ_FUNCTIONS.items()}
