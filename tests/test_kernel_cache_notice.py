"""The "compiling the controller's kernels" notice appears only when numba's cache lacks them, and
names where the cache lives."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from hlip.planner import compensation_kernel
from hlip.robots.cassie import kernels, switch_kernels, tick_kernels
from hlip.robots.cassie.model import load_model
from hlip.sim import rows
from hlip.sim.loop import warm_up, warm_up_cached, warm_up_kernels


def test_cached_after_compiling_and_the_folder_exists() -> None:
    """After :func:`warm_up` (and the rows' warm-up, as the walk runs them) the notice's predicate
    holds: every kernel they call from Python is in numba's cache (also when this test runs alone,
    with nothing else compiled in the process)."""
    warm_up(load_model())
    rows.warm_up()
    assert warm_up_cached() is True
    assert tick_kernels.cached_on_disk() is True  # the fused tick: warm_up's standing and SSP ticks
    assert compensation_kernel.cached_on_disk() is True  # the touchdown: the planner's construction
    assert switch_kernels.cached_on_disk() is True  # the lift-off: warm_up's first step
    folder = kernels.cache_dir()
    assert folder is not None and Path(folder).is_dir()
    assert any(p.suffix == ".nbi" for p in Path(folder).iterdir())


_ENTRIES = """
import importlib, pkgutil
import hlip
from numba.core.registry import CPUDispatcher
from hlip.robots.cassie import load_model
from hlip.sim import rows
from hlip.sim.loop import warm_up, warm_up_kernels
warm_up(load_model())
rows.warm_up()
used = set()
for info in pkgutil.walk_packages(hlip.__path__, "hlip."):
    mod = importlib.import_module(info.name)
    for name, obj in vars(mod).items():
        if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == mod.__name__ and obj.overloads:
            used.add(mod.__name__ + "." + name)
listed = {f.py_func.__module__ + "." + f.__name__ for f in warm_up_kernels()}
print(sorted(used - listed), sorted(listed - used))
"""


def test_the_notice_asks_about_what_warm_up_calls() -> None:
    """In a fresh process (its kernels loaded from the cache this suite's runs filled), the numba
    dispatchers that :func:`warm_up` and the rows' warm-up leave with a compiled signature are
    exactly :func:`warm_up_kernels`: the walk's "compiling the controller's kernels" notice
    (``warm_up_cached``) asks about what a run would compile, no more (a kernel only the reference
    solvers or the opt-in contact elimination call made the notice appear on every run) and no
    less (a kernel missing from the list would compile without it)."""
    assert len(warm_up_kernels()) == len(set(warm_up_kernels()))
    r = subprocess.run([sys.executable, "-c", _ENTRIES], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout.strip() == "[] []", r.stdout


def test_an_empty_cache_is_reported_with_its_folder(tmp_path: Path) -> None:
    code = "from hlip.robots.cassie import kernels; print(kernels.cached_on_disk(), kernels.cache_dir())"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    cached, folder = r.stdout.split()
    assert cached == "False"
    assert folder.startswith(str(tmp_path))


def test_a_walk_after_warm_up_prints_no_compiling_notice() -> None:
    """``hlip cassie walk`` with the kernels cached (this process's warm-up filled the cache) says
    nothing about compiling: the notice that used to appear on every run (its check asked about
    kernels no walk compiles) is gone."""
    warm_up(load_model())
    rows.warm_up()
    cmd = [sys.executable, "-m", "hlip", "cassie", "walk", "--duration", "0.05", "--json"]
    r = subprocess.run(
        [*cmd, "--estimator", "truth", "--sensors", "ideal"], capture_output=True, text=True, timeout=600
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert "compiling" not in r.stderr, r.stderr
