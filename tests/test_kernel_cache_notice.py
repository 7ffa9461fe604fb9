"""The "compiling the controller's kernels" notice appears only when numba's cache lacks them, and
names where the cache lives."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from hlip.planner import compensation_kernel, step_law
from hlip.robots.cassie import kernels, switch_kernels, tick_kernels
from hlip.robots.cassie.model import load_model
from hlip.sim.loop import warm_up
from hlip.wbc import kernels as qp_kernels
from hlip.wbc.solvers import dual_active_set


def test_cached_after_compiling_and_the_folder_exists() -> None:
    warm_up(load_model())
    assert kernels.cached_on_disk() is True
    assert qp_kernels.cached_on_disk() is True
    assert dual_active_set.cached_on_disk() is True  # the default QP solver is compiled by warm_up
    assert step_law.cached_on_disk() is True  # the step law runs on warm_up's SSP tick
    assert tick_kernels.cached_on_disk() is True  # the fused tick: warm_up's standing and SSP ticks
    assert compensation_kernel.cached_on_disk() is True  # the touchdown: the planner's construction
    assert switch_kernels.cached_on_disk() is True  # the lift-off: warm_up's first step
    folder = kernels.cache_dir()
    assert folder is not None and Path(folder).is_dir()
    assert any(p.suffix == ".nbi" for p in Path(folder).iterdir())


def test_an_empty_cache_is_reported_with_its_folder(tmp_path: Path) -> None:
    code = "from hlip.robots.cassie import kernels; print(kernels.cached_on_disk(), kernels.cache_dir())"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stderr
    cached, folder = r.stdout.split()
    assert cached == "False"
    assert folder.startswith(str(tmp_path))
