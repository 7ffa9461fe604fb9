"""The ``hlip`` executable's first module: it makes Ctrl-C during start-up end in one line.

Importing this module (only the console script does) installs a SIGINT / SIGTERM handler that
prints ``hlip: interrupted`` and exits at once with 128 + the signal number: during start-up there
is nothing to clean up (no pool, no output yet). :func:`run` then imports the command line, whose
:func:`hlip.cli.main` replaces the handler by the one that unwinds (:mod:`hlip.interrupts`).

Before this module runs, the interpreter is still starting (``site`` and the ``.pth`` hooks of
installed packages); a signal there gets Python's default behaviour, which hlip cannot change.
"""

import os
import signal
import sys


def _exit_now(signum: int, frame: object) -> None:
    os.write(2, b"hlip: terminated\n" if signum == signal.SIGTERM else b"hlip: interrupted\n")
    os._exit(128 + signum)


signal.signal(signal.SIGINT, _exit_now)
signal.signal(signal.SIGTERM, _exit_now)

__all__ = ["run"]


def run() -> None:
    """Entry point of the ``hlip`` executable (:func:`hlip.cli.run`)."""
    from hlip.cli import run as cli_run

    sys.exit(cli_run())
