"""The ``hlip`` command line.

Subcommands are registered by modules (each has ``register(subparsers)``), so every layer owns its
own commands: :mod:`hlip.cli_hlip` (``orbit``, ``stabilize``), :mod:`hlip.experiments.cli`
(``figures``), :mod:`hlip.aslip.cli` (``aslip ...``), :mod:`hlip.cassie.cli` (``cassie ...``).

Conventions: ``--json`` prints one JSON document on stdout; progress and warnings go to stderr; bad
input exits with code 2 and one line ``hlip: error: ...`` naming the value and its valid range.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from hlip.errors import HLIPError, InvalidParameter

__all__ = [
    "EXIT_BAD_INPUT",
    "ArgumentParser",
    "build_parser",
    "emit",
    "finite_float",
    "main",
    "nonnegative_float",
    "positive_float",
    "real_number",
]

EXIT_BAD_INPUT = 2
_COMMAND_MODULES = (
    "hlip.cli_hlip",
    "hlip.experiments.cli",
    "hlip.aslip.cli",
    "hlip.cassie.cli",
    "hlip.sweep.cli",
)


# argparse alone reads only "-3" and "-0.5" as negative numbers; "-1e-3" or "-inf" would be taken for
# options ("expected one argument"). This matcher accepts every float spelling.
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)


class ArgumentParser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage dump), exit code 2, and negative numbers in any float
    syntax (``--x0 -1e-3``) read as values."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(f"hlip: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def real_number(text: str, valid: str) -> float:
    """Parse a finite real number; on failure raise the argparse error naming ``text`` and ``valid``."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}")
    return value


def finite_float(text: str) -> float:
    """argparse type: a finite real number."""
    return real_number(text, "a finite real number")


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    value = real_number(text, "a finite real number > 0")
    if value <= 0:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be a finite real number > 0")
    return value


def nonnegative_float(text: str) -> float:
    """argparse type: a finite number >= 0."""
    value = real_number(text, "a finite real number >= 0")
    if value < 0:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be a finite real number >= 0")
    return value


def emit(payload: Any, as_json: bool, text: Callable[[], str] | None = None) -> None:
    """Print ``payload`` as JSON (``as_json``) or as the human-readable ``text()``."""
    if as_json:
        json.dump(payload, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        sys.stdout.write((text() if text is not None else json.dumps(payload, indent=2)) + "\n")


def build_parser() -> ArgumentParser:
    """The full parser with every registered subcommand."""
    parser = ArgumentParser(
        prog="hlip", description="H-LIP walking: orbits, stepping stabilization, aSLIP and Cassie."
    )
    parser.add_argument("--version", action="store_true", help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=ArgumentParser)
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:  # a layer not installed or not written yet
            if exc.name is not None and name.startswith(exc.name):
                continue
            raise
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``hlip`` command; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.version:
        from hlip import __version__

        print(__version__)
        return 0
    func = getattr(args, "func", None)
    if func is None:
        parser.print_help(sys.stderr)
        return EXIT_BAD_INPUT
    try:
        code = func(args)
    except InvalidParameter as exc:
        sys.stderr.write(f"hlip: error: {exc}\n")
        return EXIT_BAD_INPUT
    except HLIPError as exc:
        sys.stderr.write(f"hlip: error: {exc}\n")
        return 1
    except KeyboardInterrupt:
        sys.stderr.write("hlip: interrupted\n")
        return 130
    return int(code or 0)


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
