"""Commands of the learning layer (`train`, `evaluate`, `experiment`, `view`, `figures`,
`demo`, `baseline`, `tune-stepping`, `bench`), each in its module of `rl.faces.commands`, and
what the layer adds to the lower layers' commands (`lower_layers`)."""

from __future__ import annotations

import argparse

from rl.faces.commands import (
    baseline,
    bench,
    demo,
    evaluate,
    experiment,
    figures,
    lower_layers,
    train,
    tune_stepping,
    view,
)

__all__ = ["register"]

COMMANDS = (
    lower_layers,
    baseline,
    tune_stepping,
    bench,
    train,
    evaluate,
    experiment,
    demo,
    view,
    figures,
)
"""In the order of `guidewalk --help`."""


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    for command in COMMANDS:
        command.register(subparsers, common, parsers)
