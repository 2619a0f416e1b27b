"""Immutable records on the per-message path, made without their generated constructor.

A frozen dataclass's ``__init__`` sets every field through ``object.__setattr__``
(about 0.4 us a field here): for the records the live node makes on every message
(a load, a prepared sample, a batch of one, its estimates: some 40 fields) that
was about 15 us, a tenth of the node's tension callback measured in-process. :func:`make_record` fills the instance's
``__dict__`` in one step instead. The caller gives every field; the tests hold
each use to the constructor's result (tests/test_warm_start.py).
"""

from __future__ import annotations

from typing import Any, TypeVar

__all__ = ["make_record"]

T = TypeVar("T")


def make_record(cls: type[T], values: dict[str, Any]) -> T:
    """An instance of the frozen dataclass ``cls`` (without slots) holding ``values``, every field by
    name, as ``cls(**values)`` would; its ``__post_init__``, if any, is not run: the values must be what it
    would leave them."""
    out = object.__new__(cls)
    out.__dict__.update(values)
    return out
