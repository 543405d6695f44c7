"""The `guidewalk` command line: a thin layer over the packages' Python API.

Each package that offers commands has a `cli` module with `register(subparsers, common, parsers)`,
called lowest layer first: `parsers` maps a command's words ("analyze compass") to its parser, so
that a higher layer can add options to a lower layer's command without the lower layer importing
it. Each command's `run(args)` returns a JSON-able dict, which is printed as one JSON object with
`--json` and as a readable table without (or by the command's own `render(result)`). Errors a
user can fix (bad input, a search that did not converge, a missing file) end in one line on
stderr and exit 2.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
import sys
import warnings
from collections.abc import Mapping, Sequence
from typing import Any, TextIO

COMMAND_MODULES = ("robots.cli", "toolbox.cli", "controllers.cli", "rl.faces.cli")
USER_ERRORS: tuple[type[BaseException], ...] = (ValueError, FileNotFoundError, KeyError)


class DefaultsHelpFormatter(argparse.HelpFormatter):
    """--help with each option's default after its help, unless the help states it already or
    there is none to state (argparse's ArgumentDefaultsHelpFormatter also shows None and False)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        default = action.default
        unstated = default is None or isinstance(default, bool) or default == argparse.SUPPRESS
        if unstated or not action.option_strings or "(default" in text:
            return action.help
        return f"{text} (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose --help shows the defaults; its subcommands' parsers are too."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", DefaultsHelpFormatter)
        super().__init__(*args, **kwargs)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="guidewalk",
        description="Teach simulated bipeds to walk: compass-walker dynamics, the walking "
        "automaton, the parent system and RL fine-tuning.",
    )
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    parsers: dict[str, argparse.ArgumentParser] = {}
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name in (name, name.partition(".")[0]):  # that layer has no commands yet
                continue
            raise
        module.register(subparsers, common, parsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    _headless_rendering()
    warnings.showwarning = _show_warning
    args = build_parser().parse_args(argv)
    try:
        result = args.run(args)
    except USER_ERRORS + _domain_errors() as exc:
        if os.environ.get("GUIDEWALK_TRACEBACK"):
            raise
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"guidewalk: error: {message}", file=sys.stderr)
        return 2
    if result is None:
        return 0
    if getattr(args, "json", False):
        print(json.dumps(_jsonable(result)))
    else:
        render = getattr(args, "render", None)
        print(render(result) if render else format_table(result))
    return 0


_python_showwarning = warnings.showwarning


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """guidewalk's own warnings as one line, "guidewalk: warning: ...", on stderr; the others as
    Python shows them."""
    from toolbox.errors import GuidewalkWarning

    if issubclass(category, GuidewalkWarning):
        print(f"guidewalk: warning: {message}", file=sys.stderr)
    else:
        _python_showwarning(message, category, filename, lineno, file, line)


def _headless_rendering() -> None:
    """MuJoCo picks its OpenGL backend when it is imported: without a display, EGL, so that
    `view --video` renders offscreen. An explicit MUJOCO_GL wins."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        os.environ.setdefault("MUJOCO_GL", "egl")


def _domain_errors() -> tuple[type[BaseException], ...]:
    from toolbox.errors import GuidewalkError

    return (GuidewalkError,)


def _jsonable(value: Any) -> Any:
    """Plain JSON types; non-finite floats become null so that the output stays valid JSON."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, str):
        return value
    if isinstance(value, Sequence) or hasattr(value, "tolist"):
        value = value.tolist() if hasattr(value, "tolist") else value
        return (
            [_jsonable(v) for v in value] if isinstance(value, list | tuple) else _jsonable(value)
        )
    if isinstance(value, bool) or value is None or isinstance(value, int):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if hasattr(value, "item"):
        return _jsonable(value.item())
    return str(value)


def format_table(result: Mapping[str, Any], indent: int = 0) -> str:
    """A readable rendering of a nested result: one `key  value` line per leaf."""
    width = max((len(str(k)) for k in result), default=0)
    lines = []
    pad = " " * indent
    for key, value in result.items():
        if isinstance(value, Mapping):
            lines.append(f"{pad}{key}:")
            lines.append(format_table(value, indent + 2))
        elif isinstance(value, list) and value and isinstance(value[0], Mapping):
            lines.append(f"{pad}{key}:")
            for item in value:
                lines.append(format_table(item, indent + 2))
                lines.append("")
        else:
            lines.append(f"{pad}{str(key).ljust(width)}  {format_value(value)}")
    return "\n".join(line for line in lines if line is not None)


def format_value(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list | tuple) or hasattr(value, "tolist"):
        items = value.tolist() if hasattr(value, "tolist") else value
        return "[" + ", ".join(format_value(v) for v in items) + "]"
    return str(value)


if __name__ == "__main__":
    sys.exit(main())
