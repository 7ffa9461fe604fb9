"""Shared pieces of the command lines: the one-line-error argument parser, number types, ``emit``.

Conventions: ``--json`` prints one JSON document on stdout; progress and warnings go to stderr; bad
input exits with code 2 (:data:`EXIT_BAD_INPUT`) and one line ``hlip: error: ...`` naming the value
and its valid range.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable
from typing import Any, NoReturn

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_BROKEN_PIPE",
    "MAX_SIM_TIME_S",
    "ArgumentParser",
    "bounded_float",
    "emit",
    "finite_float",
    "nonnegative_float",
    "positive_float",
    "real_number",
]

EXIT_BAD_INPUT = 2
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a C tool killed by the closed pipe reports
MAX_SIM_TIME_S = 600.0  # [s] largest simulated time of one run (Cassie logs every 0.5 ms tick: ~1 GB)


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


def bounded_float(lo: float, hi: float, unit: str, *, open_lo: bool = False) -> Callable[[str], float]:
    """argparse type: a finite number in ``[lo, hi]`` (``(lo, hi]`` with ``open_lo``) in ``unit``;
    the error names the value and the range."""
    valid = f"a number in {'(' if open_lo else '['}{lo:g}, {hi:g}] {unit}".rstrip()

    def parse(text: str) -> float:
        value = real_number(text, valid)
        if not (lo < value <= hi if open_lo else lo <= value <= hi):
            raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}")
        return value

    parse.__name__ = "number"
    return parse


def emit(payload: Any, as_json: bool, text: Callable[[], str] | None = None) -> None:
    """Print ``payload`` as JSON (``as_json``) or as the human-readable ``text()``."""
    if as_json:
        json.dump(payload, sys.stdout, indent=2, allow_nan=False)
        sys.stdout.write("\n")
    else:
        sys.stdout.write((text() if text is not None else json.dumps(payload, indent=2)) + "\n")
