"""The one range check of every setting: a clear ``ValueError`` naming the field and its allowed range.

A configuration dataclass declares each bounded field's range with its default (``ranged``) and checks
them all in ``__post_init__`` with ``check_fields``; bounds that depend on another field stay explicit.

Booleans and NaN are refused (``True`` is an ``int`` to Python, and NaN compares false with every bound).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import field, fields
from typing import Any


def check_range(name: str, value: Any, low: float, high: float, *, low_open: bool = False) -> None:
    """Raise unless ``low <= value <= high`` (``low < value`` with ``low_open``) for a real number."""
    ok = isinstance(value, int | float) and not isinstance(value, bool) and not math.isnan(value)
    if ok:
        ok = (value > low if low_open else value >= low) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ValueError(f"{name} must be in {bracket}{low}, {high}], got {value!r}")


def check_choice(name: str, value: Any, allowed: Iterable[Any]) -> None:
    """Raise unless ``value`` is one of ``allowed``."""
    allowed = list(allowed)
    if value not in allowed:
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")


def check_int(name: str, value: Any, low: int, high: int) -> None:
    """Raise unless ``value`` is an integer (a bool is not) with ``low <= value <= high``."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")


def ranged(default: Any, low: float, high: float, *, low_open: bool = False) -> Any:
    """A dataclass field with its allowed range, which ``check_fields`` holds it to."""
    return field(default=default, metadata={"range": (low, high, low_open)})


def check_fields(config: Any, prefix: str = "") -> None:
    """``check_range`` every ``ranged`` field of the dataclass ``config``, in order, named ``prefix + name``."""
    for f in fields(config):
        bounds = f.metadata.get("range")
        if bounds is not None:
            low, high, low_open = bounds
            check_range(prefix + f.name, getattr(config, f.name), low, high, low_open=low_open)
