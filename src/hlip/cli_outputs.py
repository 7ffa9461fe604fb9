"""Output files of the command line: checked before any work starts, written whole or not at all.

Every option that names an output (``--log``, ``--plot``, ``--video``, ``--out``) goes through
:func:`check_output_file` or :func:`check_output_dir` before the command simulates or optimizes
anything, so a bad path costs a second, not a run: the path must not be an existing folder (files)
or an existing file (folders), and the nearest existing folder above it must accept a new file
(probed by creating and removing a temporary file there; nothing else is created). Missing folders
are created when the output is written.

:func:`atomic_output` writes a file under a temporary name next to it and renames it into place
only when the writer returned, so an interrupted or failed command leaves the previous file (or
none), never a truncated one.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from hlip.errors import InvalidParameter

__all__ = ["atomic_output", "atomic_outputs", "check_output_dir", "check_output_file"]


def _nearest_existing(p: Path) -> Path:
    q = p
    while not q.exists():
        if q.parent == q:
            break
        q = q.parent
    return q


def _probe_writable(folder: Path, option: str, value: str) -> None:
    """Raise InvalidParameter unless a new file can be created in ``folder`` (which exists)."""
    if not folder.is_dir():
        raise InvalidParameter(option, value, f"a path below a folder ({str(folder)!r} is a file)")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".hlip-write-probe-")
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise InvalidParameter(
            option, value, f"a path where files can be written ({str(folder)!r}: {reason})"
        ) from None
    os.close(fd)
    os.unlink(tmp)


def check_output_file(value: str | os.PathLike[str], option: str) -> Path:
    """``value`` as a Path if a file can be written there, else :class:`InvalidParameter` naming
    ``option`` (e.g. ``"--video"``), the value and what would be valid."""
    text = os.fspath(value)
    if not text:
        raise InvalidParameter(option, text, "a non-empty file path")
    p = Path(text).expanduser()
    if p.is_dir():
        raise InvalidParameter(option, text, "a file path, not an existing folder")
    if p.exists() and not os.access(p, os.W_OK):
        raise InvalidParameter(option, text, "a file that can be overwritten (permission denied)")
    _probe_writable(_nearest_existing(p.parent), option, text)
    return p


def check_output_dir(value: str | os.PathLike[str], option: str) -> Path:
    """``value`` as a Path if it is (or can become) a folder that accepts files, else
    :class:`InvalidParameter` naming ``option``, the value and what would be valid."""
    text = os.fspath(value)
    if not text:
        raise InvalidParameter(option, text, "a non-empty folder path")
    p = Path(text).expanduser()
    if p.exists() and not p.is_dir():
        raise InvalidParameter(option, text, "a folder, not an existing file")
    _probe_writable(_nearest_existing(p), option, text)
    return p


def _partial(p: Path) -> Path:
    # The suffix is kept: writers (matplotlib, imageio) choose the format from it.
    return p.with_name(f".{p.stem}.partial-{os.getpid()}{p.suffix}")


@contextlib.contextmanager
def atomic_outputs(paths: Sequence[str | os.PathLike[str]]) -> Iterator[list[Path]]:
    """Temporary paths for ``paths`` (same folders, created if missing); on a normal exit each is
    renamed onto its target, on an exception (``KeyboardInterrupt`` included) they are removed."""
    targets = [Path(p).expanduser() for p in paths]
    for t in targets:
        t.parent.mkdir(parents=True, exist_ok=True)
    temps = [_partial(t) for t in targets]
    try:
        yield temps
    except BaseException:
        for tmp in temps:
            with contextlib.suppress(OSError):
                tmp.unlink()
        raise
    for tmp, t in zip(temps, targets, strict=True):
        os.replace(tmp, t)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike[str]) -> Iterator[Path]:
    """:func:`atomic_outputs` for one file."""
    with atomic_outputs([path]) as (tmp,):
        yield tmp
