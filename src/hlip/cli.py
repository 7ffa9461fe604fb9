"""The ``hlip`` command line.

Subcommands are registered by modules (each has ``register(subparsers)``), so every layer owns its
own commands: :mod:`hlip.apps.hlip_cli` (``orbit``, ``stabilize``), :mod:`hlip.apps.figures_cli`
(``figures``), :mod:`hlip.apps.aslip_cli` (``aslip ...``), :mod:`hlip.apps.cassie_cli` (``cassie ...``).

Conventions: ``--json`` prints one JSON document on stdout; progress and warnings go to stderr; bad
input exits with code 2 and one line ``hlip: error: ...`` naming the value and its valid range.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

from hlip.apps.cli_common import (
    EXIT_BAD_INPUT,
    ArgumentParser,
    emit,
    finite_float,
    nonnegative_float,
    positive_float,
    real_number,
)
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

_COMMAND_MODULES = (
    "hlip.apps.hlip_cli",
    "hlip.apps.figures_cli",
    "hlip.apps.aslip_cli",
    "hlip.apps.cassie_cli",
    "hlip.sweep.cli",
)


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
