"""The ``hlip`` command line.

Subcommands are registered by modules (each has ``register(subparsers)``), so every layer owns its
own commands: :mod:`hlip.apps.hlip_cli` (``orbit``, ``stabilize``), :mod:`hlip.apps.figures_cli`
(``figures``), :mod:`hlip.apps.aslip_cli` (``aslip ...``), :mod:`hlip.apps.cassie_cli` (``cassie ...``).

Conventions: ``--json`` prints one JSON document on stdout; progress and warnings go to stderr; bad
input exits with code 2 and one line ``hlip: error: ...`` naming the value and its valid range.
"""

from __future__ import annotations

import contextlib
import importlib
import os
import sys
from collections.abc import Sequence
from typing import NoReturn

from hlip.apps.cli_common import (
    EXIT_BAD_INPUT,
    EXIT_BROKEN_PIPE,
    MAX_SIM_TIME_S,
    ArgumentParser,
    bounded_float,
    emit,
    finite_float,
    nonnegative_float,
    positive_float,
    real_number,
)
from hlip.errors import HLIPError, InvalidParameter, ModelLoadError

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_BROKEN_PIPE",
    "MAX_SIM_TIME_S",
    "ArgumentParser",
    "bounded_float",
    "build_parser",
    "emit",
    "finite_float",
    "main",
    "nonnegative_float",
    "positive_float",
    "real_number",
    "run",
]

_COMMAND_MODULES = (
    "hlip.apps.hlip_cli",
    "hlip.apps.figures_cli",
    "hlip.apps.aslip_cli",
    "hlip.apps.cassie_cli",
    "hlip.apps.sweep_cli",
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


def run() -> NoReturn:
    """The ``hlip`` executable: :func:`main` on ``sys.argv``, then exit. After an interrupt the
    process ends at once (:func:`hlip.interrupts.exit_now`: the pools' workers are already killed,
    outputs are renamed into place only when complete, so the interpreter's shutdown, which joins
    threads and children, has nothing left to do)."""
    raise SystemExit(main(None, _command=True))


def main(argv: Sequence[str] | None = None, *, _command: bool = False) -> int:
    """Run the ``hlip`` command line on ``argv`` (default ``sys.argv[1:]``); returns the exit code.

    SIGINT / SIGTERM at any moment (imports included) end it with one line ``hlip: interrupted``
    and exit code 130 (143 for SIGTERM), see :mod:`hlip.interrupts`. Called from Python (not
    through :func:`run`), the caller's signal handlers are restored on return."""
    from hlip import interrupts

    previous = interrupts.install_cli_handlers()
    interrupted = False
    try:
        code = _main(argv)
        if not interrupts.was_interrupted():
            return code
        raise KeyboardInterrupt  # the signal was turned into another outcome on its way up
    except BaseException as exc:
        # A KeyboardInterrupt raised inside a C extension's import or call can surface as another
        # exception (e.g. ImportError "initialization failed" from import mujoco): after a signal,
        # any exception is the interrupt.
        if not (isinstance(exc, KeyboardInterrupt) or interrupts.was_interrupted()):
            raise
        interrupted = True
        code = interrupts.exit_code()
        with contextlib.suppress(OSError, ValueError):
            sys.stderr.write(interrupts.interrupt_message() + "\n")
            sys.stderr.flush()
        if _command:
            interrupts.exit_now(code)
        return code
    finally:
        if not (_command and interrupted):
            interrupts.restore_handlers(previous)


def _main(argv: Sequence[str] | None) -> int:
    from hlip import interrupts
    from hlip.headless import choose_gl_backend

    try:
        choose_gl_backend()  # before any command module imports mujoco
    except InvalidParameter as exc:
        sys.stderr.write(f"hlip: error: {exc}\n")
        return EXIT_BAD_INPUT
    parser = build_parser()
    args = parser.parse_args(argv)
    interrupts.check_interrupted()  # a signal during the imports whose exception a library swallowed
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
        sys.stdout.flush()
    except Exception as exc:
        if interrupts.was_interrupted():  # not an error of its own: report the interrupt instead
            raise KeyboardInterrupt from None
        return _report(exc)
    return int(code or 0)


def _report(exc: Exception) -> int:
    """One stderr line for a failed command and its exit code; unexpected exceptions propagate."""
    if isinstance(exc, InvalidParameter | ModelLoadError):  # bad input, or a model that is not there
        sys.stderr.write(f"hlip: error: {exc}\n")
        return EXIT_BAD_INPUT
    if isinstance(exc, HLIPError):
        sys.stderr.write(f"hlip: error: {exc}\n")
        return 1
    if isinstance(exc, BrokenPipeError):  # stdout closed early (``hlip ... | head``): end quietly
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    if isinstance(exc, OSError):  # a file that could not be read or written during the run
        name = f" {exc.filename!r}" if exc.filename else ""
        sys.stderr.write(f"hlip: error: cannot access{name}: {exc.strerror or exc}\n")
        return 1
    raise exc


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so the interpreter's final flush does not report the broken pipe."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


if __name__ == "__main__":  # pragma: no cover
    run()
