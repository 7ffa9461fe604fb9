"""hlip.numba_cache.ensure_fresh: a cached kernel whose callee's file changed is compiled afresh."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

from hlip import numba_cache

CALLEE = "from numba import njit\n\n\n@njit(cache=True)\ndef value():\n    return {v}\n"
CALLER = textwrap.dedent(
    """
    import sys
    from pathlib import Path

    from numba import njit

    from hlip import numba_cache

    if sys.argv[1] == "check":
        numba_cache.ensure_fresh(Path(__file__).parent)

    from pkg.callee import value


    @njit(cache=True)
    def caller():
        return value() + 0
    """
)


def _package(tmp: Path, v: int) -> Path:
    pkg = tmp / "pkg"
    pkg.mkdir(exist_ok=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "callee.py").write_text(CALLEE.format(v=v))
    (pkg / "caller.py").write_text(CALLER)
    return pkg


def _run(tmp: Path, mode: str) -> int:
    code = f"import sys; sys.argv = ['x', '{mode}']; import runpy; " + (
        "g = runpy.run_path('pkg/caller.py', run_name='pkg.caller'); print(g['caller']())"
    )
    env = dict(os.environ, PYTHONPATH=str(tmp), NUMBA_CACHE_DIR="")
    env.pop("NUMBA_CACHE_DIR")
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp, env=env, capture_output=True, text=True, check=True
    )
    return int(out.stdout.split()[-1])


def test_kernel_sources_and_stamp(tmp_path: Path) -> None:
    """The scan finds the files holding ``cache=True`` (not the others); the first check deletes
    their cached kernels and records the sources' hash; an unchanged tree deletes nothing; an edit of
    one kernel file deletes every kernel file's cache entries, not only its own."""
    pkg = _package(tmp_path, 1)
    (pkg / "plain.py").write_text("x = 1\n")
    assert [p.name for p in numba_cache.kernel_sources(pkg)] == ["callee.py", "caller.py"]
    cache = pkg / "__pycache__"
    cache.mkdir()

    def entries() -> None:
        for stem in ("callee", "caller", "plain"):
            (cache / f"{stem}.f-1.py311.nbi").write_text("")
            (cache / f"{stem}.f-1.py311.1.nbc").write_text("")

    entries()
    assert numba_cache.ensure_fresh(pkg)  # no stamp yet
    assert sorted(p.name for p in cache.glob("*.nb?")) == ["plain.f-1.py311.1.nbc", "plain.f-1.py311.nbi"]
    entries()
    assert not numba_cache.ensure_fresh(pkg) and len(list(cache.glob("*.nb?"))) == 6
    (pkg / "callee.py").write_text(CALLEE.format(v=2))
    assert numba_cache.ensure_fresh(pkg)
    assert not list(cache.glob("caller.*")) and not list(cache.glob("callee.*"))


def test_an_edited_callee_recompiles_its_cached_caller(tmp_path: Path) -> None:
    """Two processes, a cached kernel calling a cached kernel of another file: after the callee's
    file changes (the caller's file untouched), the caller returns the new value."""
    _package(tmp_path, 1)
    assert _run(tmp_path, "check") == 1
    (tmp_path / "pkg" / "callee.py").write_text(CALLEE.format(v=2))
    assert _run(tmp_path, "check") == 2
