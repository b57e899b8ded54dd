"""Checking operation parameters: one message style for every strategy."""
from __future__ import annotations

import math
from typing import Any


def number(where: str, name: str, value: Any, positive: bool = False) -> float:
    """`value` as a finite float; ValueError naming the operation and parameter otherwise."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: {name} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ValueError(f"{where}: {name} must be finite, got {v}")
    if positive and v <= 0:
        raise ValueError(f"{where}: {name} must be positive, got {v:g} mm")
    return v
