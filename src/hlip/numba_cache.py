"""numba's on-disk cache of compiled kernels: where it lives and whether it holds a kernel set.

The compiled tick (:mod:`hlip.robots.cassie.kernels`, :mod:`hlip.wbc.kernels`) is compiled by numba
with ``cache=True``: once per source, numba version and CPU, then loaded from ``__pycache__`` next to
the source (or under ``NUMBA_CACHE_DIR``). The walk CLI says when a run is about to compile them
(tens of seconds) and where the cache is; these two functions answer that without compiling.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

__all__ = ["cache_dir", "cached_on_disk"]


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
