"""Same configuration, same log: walks repeated in fresh processes are bit-identical (issue 15).

Two new interpreters (the venv's python) each run the same walk ``_REPEATS`` times in a row; all the
logs must be equal bit for bit: ``np.array_equal`` on the arrays and ``==`` on the step events, no
tolerance. Before the fix the CLF-QP ran on ProxQP's AVX-512 build, whose results depend on the heap
address of the solver's LDLT storage (:mod:`hlip.wbc.solvers.proxqp_build`); that address differs between
processes and between runs in one process, and the torques differed from the first tick (~1e-10
N m). Two logs then matched by chance in about half of the pairs (measured); six logs in a few per
cent, so the Cassie test fails on that code nearly always (checked: it failed in 3 of 3 tries, at
run 1, the second run of the first process).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

# stand 1 s, command at 1.5 s, about five steps by 2.5 s
_CASSIE = """
import json, sys
import numpy as np
from hlip.sim.walk import WalkConfig, run_walk
config = WalkConfig(sagittal="p2", coronal="p2", velocity=(-0.25, -0.25), duration=2.5, command_time=1.5)
for r in range(int(sys.argv[2])):
    log = run_walk(config)
    np.savez(f"{sys.argv[1]}_{r}.npz", torques=log.torques, qpos=log.qpos, qvel=log.qvel,
             domain=log.domain, qp_delta=log.qp_delta)
    open(f"{sys.argv[1]}_{r}.json", "w").write(json.dumps(log.steps))
"""

_ASLIP = """
import dataclasses, json, sys
import numpy as np
from hlip.aslip.walking import get_gait, walk
from hlip.robots.cassie.leg_spring import cassie_aslip_params as default_params
gait, _ = get_gait(default_params())
for k in range(int(sys.argv[2])):
    r = walk(gait, default_params(), "p2", 0.3, t_command=0.5, duration=3.0, record=True)
    np.savez(f"{sys.argv[1]}_{k}.npz", t=r.sim.log.t, X=r.sim.log.X, F=r.sim.log.F, feet=r.sim.log.feet)
    open(f"{sys.argv[1]}_{k}.json", "w").write(json.dumps(
        {"steps": [dataclasses.asdict(s) for s in r.sim.steps], "events": r.sim.events}))
"""

_REPEATS = 3  # runs per process
Run = tuple[dict[str, np.ndarray], object]


def _run_in_two_processes(script: str, tmp_path: Path) -> list[Run]:
    out: list[Run] = []
    for k in range(2):
        stem = tmp_path / f"process{k}"
        subprocess.run([sys.executable, "-c", script, str(stem), str(_REPEATS)], check=True, timeout=900)
        for r in range(_REPEATS):
            with np.load(f"{stem}_{r}.npz") as z:
                arrays = {name: z[name] for name in z.files}
            out.append((arrays, json.loads(Path(f"{stem}_{r}.json").read_text())))
    return out


def _assert_identical(runs: list[Run]) -> None:
    a, ev_a = runs[0]
    for i, (b, ev_b) in enumerate(runs[1:], start=1):
        assert a.keys() == b.keys()
        for name in a:
            assert a[name].shape == b[name].shape, (i, name)
            diff = np.abs(a[name].astype(float) - b[name].astype(float))
            first = np.argwhere(diff > 0)
            assert np.array_equal(a[name], b[name]), (
                f"run {i} (process {i // _REPEATS}): {name} differs from run 0 by up to {diff.max():.3g}, "
                f"first at row {first[0][0] if first.size else '?'}"
            )
        assert ev_a == ev_b, f"run {i}: step events differ"


@pytest.mark.slow
def test_cassie_walk_bit_identical_across_processes(tmp_path: Path) -> None:
    runs = _run_in_two_processes(_CASSIE, tmp_path)
    arrays, steps = runs[0]
    assert arrays["qpos"].shape[0] == 5000  # 2.5 s of 0.5 ms ticks, no fall
    assert isinstance(steps, list) and len(steps) >= 3  # the walk stepped
    _assert_identical(runs)


@pytest.mark.slow
def test_aslip_walk_bit_identical_across_processes(tmp_path: Path) -> None:
    runs = _run_in_two_processes(_ASLIP, tmp_path)
    arrays, meta = runs[0]
    assert isinstance(meta, dict) and len(meta["steps"]) >= 3
    assert arrays["X"].shape[0] == 8 and arrays["X"].shape[1] > 1000
    _assert_identical(runs)


def test_qp_runs_on_the_portable_proxsuite_build() -> None:
    # hlip.wbc.solvers.proxqp imports proxsuite (one imported before it would keep its SIMD build)
    from hlip.wbc.solvers import proxqp as qp
    from hlip.wbc.solvers.proxqp_build import PORTABLE_MODULE, proxsuite_build

    assert sys.modules["proxsuite"] is qp.proxsuite
    assert proxsuite_build(qp.proxsuite) == PORTABLE_MODULE
    assert qp.proxsuite.proxqp.dense.QP.__module__.startswith(f"proxsuite.{PORTABLE_MODULE}.")
    # the stand-in used during the import is gone: the compiled instructionset is back
    assert str(getattr(sys.modules["proxsuite.instructionset"], "__file__", "")).endswith(".so")
