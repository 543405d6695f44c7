"""Keyword arguments given as data (the command line's NAME=VALUE, a run's config.json),
checked against the signature that takes them before anything is built: a parameter annotated
as a number gets a finite number, so that a slip such as `reset_noise_scale=nan` is refused in
one line instead of failing deep inside the code that uses it."""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["check_numbers", "numeric_parameters"]

_NUMBERS = frozenset({"int", "float"})


def numeric_parameters(function: Callable[..., Any]) -> dict[str, bool]:
    """The parameters of `function` (a class: its constructor) annotated as a number (int,
    float), each with whether it also takes None."""
    numeric = {}
    for name, parameter in inspect.signature(function).parameters.items():
        annotation = parameter.annotation
        text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", "")
        kinds = {part.strip() for part in text.split("|")}
        if kinds & _NUMBERS and kinds <= _NUMBERS | {"None"}:
            numeric[name] = "None" in kinds
    return numeric


def check_numbers(values: Mapping[str, Any], numeric: Mapping[str, bool], owner: str) -> None:
    """ValueError naming the first of `values` that `numeric` (`numeric_parameters`) says is a
    number but that is not a finite int or float (or None where that is taken)."""
    for name, value in values.items():
        if name not in numeric or (value is None and numeric[name]):
            continue
        is_number = isinstance(value, int | float) and not isinstance(value, bool)
        if not (is_number and math.isfinite(value)):
            raise ValueError(f"{owner}: {name} must be a finite number, got {value!r}")
