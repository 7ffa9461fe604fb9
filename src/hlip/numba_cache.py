"""numba's on-disk cache of compiled kernels: where it lives and whether it holds a kernel set.

The compiled tick (:mod:`hlip.robots.cassie.kernels`, :mod:`hlip.wbc.kernels`) is compiled by numba
with ``cache=True``: once per source, numba version and CPU, then loaded from ``__pycache__`` next to
the source (or under ``NUMBA_CACHE_DIR``). The walk CLI says when a run is about to compile them
(tens of seconds) and where the cache is; :func:`cache_dir` and :func:`cached_on_disk` answer that
without compiling.

numba decides whether a cached kernel is still valid from the stamp (modification time and size) of
the one file that defines it. A kernel that calls kernels of other files (the fused tick calls the
filter's, the detector's, the closed chain's) keeps their compiled code in its own cache entry, so an
edit of a callee's file alone leaves a stale caller running the old code. :func:`ensure_fresh`,
called by every module that defines cached kernels before it defines them, closes that gap: it
hashes the sources of all of hlip's kernel files (and numba's version) and, when the hash differs
from the one recorded beside the cache, deletes those files' cached kernels, which numba then
compiles afresh (once: tens of seconds).
"""

from __future__ import annotations

import contextlib
import hashlib
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["cache_dir", "cached_on_disk", "ensure_fresh", "kernel_sources"]

_PACKAGE = Path(__file__).resolve().parent
_MARK = "cache=True"  # the decorator argument that makes a kernel file
_STAMP = "hlip-kernel-sources.sha256"
_checked = False


def cache_dir(kernel: Any) -> str | None:
    """The folder of numba's on-disk cache of ``kernel`` (a ``@njit(cache=True)`` function); None
    when numba does not say."""
    try:
        return str(getattr(kernel, "_cache")._cache_path)  # noqa: B009 (private, untyped)
    except AttributeError:  # numba internals changed
        return None


def cached_on_disk(kernels: Sequence[Any]) -> bool | None:
    """Whether numba's on-disk cache holds every one of ``kernels`` compiled for this source, this
    numba and this CPU (None when it cannot tell). A False means the first call compiles them (tens
    of seconds); a True that they are loaded from :func:`cache_dir` (about a second)."""
    try:
        magic = getattr(kernels[0].targetctx, "codegen")().magic_tuple()  # noqa: B009
        for f in kernels:
            index = f._cache._cache_file._load_index()  # {} when missing, stale or another numba
            if not any(len(key) > 1 and key[1] == magic for key in index):
                return False
        return True
    except (AttributeError, TypeError, ValueError, OSError, IndexError):  # numba internals changed
        return None


def kernel_sources(package: Path = _PACKAGE) -> list[Path]:
    """hlip's files that define cached kernels (the ones whose source holds ``cache=True``), sorted."""
    own = Path(__file__).resolve()
    return sorted(p for p in package.rglob("*.py") if p != own and _MARK in p.read_text(encoding="utf-8"))


def _digest(files: Sequence[Path], package: Path) -> str:
    import numba

    h = hashlib.sha256(numba.__version__.encode())
    for p in files:
        h.update(str(p.relative_to(package)).encode() + b"\0" + p.read_bytes() + b"\0")
    return h.hexdigest()


def _cache_dirs(py_file: Path) -> list[Path]:
    """Where numba may keep ``py_file``'s kernels: ``NUMBA_CACHE_DIR``'s folder for it when set, the
    ``__pycache__`` beside it, and numba's per-user folder (its locators, in their order)."""
    from numba.core import caching, config

    dirs = []
    sub = caching._CacheLocator.get_suitable_cache_subpath(str(py_file))
    root = getattr(config, "CACHE_DIR", "")  # NUMBA_CACHE_DIR (untyped in numba's config)
    if root:
        dirs.append(Path(root) / sub)
    dirs.append(py_file.parent / "__pycache__")
    with contextlib.suppress(AttributeError, TypeError, OSError):  # numba changed / no user folder
        dirs.append(Path(caching.UserWideCacheLocator(ensure_fresh, str(py_file)).get_cache_path()))
    return dirs


def ensure_fresh(package: Path = _PACKAGE) -> bool:
    """Delete the cached kernels of ``package``'s kernel files when any of those files changed since
    they were cached (see the module docstring); once per process. Returns whether it deleted."""
    global _checked
    if _checked and package == _PACKAGE:
        return False
    _checked = package == _PACKAGE or _checked
    files = kernel_sources(package)
    digest = _digest(files, package)
    stamp = package / "__pycache__" / _STAMP
    try:
        if stamp.read_text(encoding="utf-8").strip() == digest:
            return False
    except OSError:
        pass
    deleted = False
    for f in files:
        for d in _cache_dirs(f):
            for c in (*d.glob(f"{f.stem}.*.nbi"), *d.glob(f"{f.stem}.*.nbc")):
                try:
                    c.unlink()
                    deleted = True
                except OSError:  # another process got there first, or not ours to delete
                    pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        tmp = stamp.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(digest + "\n", encoding="utf-8")
        os.replace(tmp, stamp)
    except OSError:  # a read-only install: numba's own stamps only
        pass
    return deleted
