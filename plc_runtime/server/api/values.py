"""Values and names as the API writes and compares them."""

from __future__ import annotations

import math
from typing import Any


def json_value(value: Any) -> Any:
    """JSON has no NaN or infinity; a REAL can hold them, so they travel as "nan", "inf", "-inf"."""
    if isinstance(value, float) and not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, list):
        return [json_value(v) for v in value]
    if isinstance(value, dict):
        return {k: json_value(v) for k, v in value.items()}
    return value


def norm(path: str) -> str:
    """A variable path as the runtime compares it: case and spaces do not matter."""
    return "".join(path.split()).upper()
