"""Parsers of option values, for argparse's `type=`: each returns the value or raises
argparse.ArgumentTypeError, which argparse reports in one line with the usage, exit 2."""

from __future__ import annotations

import argparse
import ast
import math
from collections.abc import Callable
from typing import Any

__all__ = ["finite", "name_value", "numbers", "positive", "size"]


def finite(text: str) -> float:
    """A finite float."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text!r}")
    return value


def positive(text: str) -> float:
    """A finite float above 0."""
    value = finite(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"expected a number above 0, got {text!r}")
    return value


def numbers(kind: type, count: int | None, metavar: str) -> Callable[[str], tuple]:
    """A parser of comma-separated numbers of `kind` (int or float), `count` of them (None:
    one or more); `metavar` names them in the error."""
    parse = finite if kind is float else kind

    def parse_numbers(text: str) -> tuple:
        try:
            values = tuple(parse(part) for part in text.split(","))
        except (ValueError, argparse.ArgumentTypeError):
            values = ()
        if not values or (count is not None and len(values) != count):
            raise argparse.ArgumentTypeError(f"expected {metavar}, got {text!r}")
        return values

    return parse_numbers


def name_value(text: str) -> tuple[str, Any]:
    """NAME=VALUE, the value a Python literal (a number, True) or else the text itself."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return name, value


def size(text: str) -> tuple[int, int]:
    """WIDTHxHEIGHT in pixels."""
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected WIDTHxHEIGHT such as 640x480, got {text!r}"
        ) from None
    return width, height
