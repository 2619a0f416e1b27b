"""Numbers as people and programs write them in ASCII: what every option, CSV cell and parameter file reads.

Python's ``float`` and ``int`` also take ``1_0`` (ten), full-width and other
Unicode digits and surrounding Unicode spaces: a typo would become a value.
Here a number is ``[+-]digits[.digits][e[+-]digits]`` (or ``.5``, ``1.``),
``inf``, ``infinity`` or ``nan`` (any case) in ASCII, with spaces or tabs
around it; an integer is ``[+-]digits``.
"""

from __future__ import annotations

import re

__all__ = ["number", "integer", "NUMBER_PATTERN", "INTEGER_PATTERN"]

NUMBER_PATTERN = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:inf|infinity|nan)",
                            re.IGNORECASE)
INTEGER_PATTERN = re.compile(r"[+-]?[0-9]+")


def number(text: str) -> float:
    """``text`` as a float (see the module notes), or ValueError.

    Examples
    --------
    >>> number(" -1.5e3 "), number(".5")
    (-1500.0, 0.5)
    >>> number("1_0")
    Traceback (most recent call last):
    ...
    ValueError: not a number: '1_0'
    """
    stripped = text.strip(" \t")
    if not NUMBER_PATTERN.fullmatch(stripped):
        raise ValueError(f"not a number: {text!r}")
    return float(stripped)


def integer(text: str) -> int:
    """``text`` as an int (ASCII decimal digits, a sign), or ValueError."""
    stripped = text.strip(" \t")
    if not INTEGER_PATTERN.fullmatch(stripped):
        raise ValueError(f"not an integer: {text!r}")
    return int(stripped)
