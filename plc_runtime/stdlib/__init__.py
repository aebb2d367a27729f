"""The standard function-block library handed to the compiler and the runtime as `LIBRARY`."""

from __future__ import annotations

from .bistables import RS, SR
from .control import DERIV_FILTER, DERIVATIVE, HYSTERESIS, INTEGRAL, LAG, PID, RAMP
from .counters import CTD, CTU, CTUD, TYPED_COUNTERS
from .edges import F_TRIG, R_TRIG
from .general_form import GENERAL_FORM
from .timers import RTC, TOF, TON, TP
from .transfer import TRANSFER_FN

LIBRARY: dict[str, type] = {
    cls.__name__: cls
    for cls in (
        TON, TOF, TP, RTC,
        CTU, CTD, CTUD,
        R_TRIG, F_TRIG,
        SR, RS,
        INTEGRAL, DERIVATIVE, PID, RAMP, HYSTERESIS, LAG, DERIV_FILTER,
        TRANSFER_FN, GENERAL_FORM,
    )
} | TYPED_COUNTERS  # fmt: skip

__all__ = ["LIBRARY"]
