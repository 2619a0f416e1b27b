"""What the commands' options share: numbers from the command line, checked, with the option named."""

from __future__ import annotations

import math

from ..errors import InputError

__all__ = ["floats", "vector", "noise"]

def floats(text: str, what: str, count: int | None = None) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise InputError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if count is not None and len(values) != count:
        raise InputError(f"{what} must have {count} comma-separated values, got {len(values)} in {text!r}")
    return values


def vector(text: str | None, what: str) -> list[float] | None:
    """Three finite numbers from ``X,Y,Z`` (None stays None)."""
    if text is None:
        return None
    values = floats(text, what, 3)
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{what} must be 3 finite numbers, got {text!r}")
    return values


def noise(value: float | None, what: str) -> None:
    if value is not None and not (math.isfinite(value) and value > 0.0):
        raise InputError(f"{what} must be finite and > 0, got {value}")
