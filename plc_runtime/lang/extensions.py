"""Blocks and types of Beremiz's own libraries, which its projects use and IEC 61131-3 does not define.

A project that uses one is refused with one sentence naming the block and its library, rather than
"unknown type", so that a Beremiz project reads as Beremiz's dialect, not as a typing mistake.
"""

from __future__ import annotations

_PY_EXT = "py_ext (Python) extension"
_SVGHMI = "SVGHMI extension"
_CSV = "py_ext CSV extension"
_LOG = "NativeLib (logging) library"

BEREMIZ: dict[str, str] = {
    "PYTHON_EVAL": _PY_EXT,
    "PYTHON_POLL": _PY_EXT,
    "PYTHON_GEAR": _PY_EXT,
    "GETBOOLSTRING": "own blocks",
    "CSV_READ_BY_STRING": _CSV,
    "CSV_READ_BY_INT": _CSV,
    "CSV_RELOAD": _CSV,
    "HMI_BOOL": _SVGHMI,
    "HMI_INT": _SVGHMI,
    "HMI_REAL": _SVGHMI,
    "HMI_STRING": _SVGHMI,
    "HMI_NODE": _SVGHMI,
    "LOGGER": _LOG,
    "LOGLEVEL": _LOG,
}


def beremiz(name: str, spelling: str) -> str | None:
    """The refusal of `name` (canonical, upper case) when it is one of Beremiz's blocks, else None."""
    library = BEREMIZ.get(name)
    if library is None:
        return None
    return f"'{spelling}' belongs to Beremiz's {library}, not IEC 61131-3, and plclab does not run it"


INLINE_C = "'{{ ... }}' is Beremiz's inline C code, not IEC 61131-3, and plclab does not run it"
