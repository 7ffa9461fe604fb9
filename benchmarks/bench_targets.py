"""Thread CPU time per call of the SSP targets and their parts, on one SSP state of a walk.

Walks the default controller (as ``hlip cassie walk``: sP2-cP2, aSLIP leg lengths, 0.2 m/s from
t = 2 s) to the first SSP tick after 2.5 s, then times each part of ``CassieController._ssp_targets``
on that state (best of 3 blocks of ``--calls`` calls, ``time.thread_time``: not counting the time
the process is preempted): the outputs kernel, the aSLIP stance profile, the H-LIP state, the
planner's step law (evaluated every ``planner.decimation`` ticks), the target kernel (through numba's
dispatcher and through the compiled overload's entry point, to show the dispatch cost) and the whole
``_ssp_targets``, plus the kinematics update, contact and loop rows, and the QP build (with its
mass solve of the stacked rows alone) and solve of the last tick's inputs.

    MENAGERIE_ROOT=../shared/menagerie .venv/bin/python benchmarks/bench_targets.py [--calls 20000]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

from hlip.domain import Domain  # noqa: E402
from hlip.robots.cassie import kernels, load_model  # noqa: E402
from hlip.robots.cassie.controller import CassieController  # noqa: E402
from hlip.robots.cassie.outputs import ssp_outputs  # noqa: E402
from hlip.sim.backend import MujocoBackend  # noqa: E402
from hlip.sim.loop import warm_up  # noqa: E402
from hlip.sim.walk import WalkConfig, controller_config  # noqa: E402
from hlip.wbc.qp import build_qp  # noqa: E402


def _cpu_us(fn: Callable[[], Any], n: int) -> float:
    best = float("inf")
    for _ in range(3):
        c0 = time.thread_time()
        for _ in range(n):
            fn()
        best = min(best, (time.thread_time() - c0) / n * 1e6)
    return best


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--calls", type=int, default=20000)
    a = p.parse_args(argv)
    model = load_model()
    warm_up(model)
    backend = MujocoBackend(model)
    obs = backend.reset()
    ctl = CassieController(model, controller_config(WalkConfig(velocity=(0.2, 0.0), command_time=2.0)))
    while obs.t_s < 2.5 or ctl.domain != Domain.SSP:
        cmd, _ = ctl.step(obs)
        obs = backend.step(cmd.torques_nm)
    s = ctl.kin.update(obs)
    t, gp, prof = obs.t_s, ctl.cfg.planner.gait, ctl.cfg.leg_profile
    st = "left" if ctl.stance.name == "LEFT" else "right"
    out = ssp_outputs(s, st)
    x = ctl._hlip_state(s)
    plan = ctl.planner.desired_steps(*x, t - ctl.t_domain, ctl.stance)
    ts = t - ctl.t_domain
    bufs = [np.zeros(out.y.shape[0]) for _ in range(5)]
    args = (
        ctl._gait_par, ts, ctl.swing_start_m, ctl.swing_z0, prof is not None, 0.85, 0.0, 0.0,
        ctl._plan_arr, ctl._plan_rate, ctl._plan_ts, ctl.step0, s.p_points_m, s.v_points_m_s,
        0 if st == "left" else 1, out.y, out.jac, s.qvel, *bufs, np.zeros(2),
        gp.leg_target == "height", s.p_ankle_m, s.p_com_m, ctl.planner.params.lam**2,
    )  # fmt: skip
    kernels.ssp_targets(*args)
    entry = kernels.ssp_targets.overloads[kernels.ssp_targets.signatures[0]].entry_point
    n = a.calls
    inp = ctl.last_inputs
    assert inp is not None
    problem = build_qp(inp, ctl._qp_ws)
    nh, nv = inp.jac_holonomic.shape
    Y = np.ones((inp.actuation.shape[1] + inp.jac_contact.shape[0] + 1 + nh, nv))
    rows: list[tuple[str, Callable[[], Any], int]] = [
        ("kinematics update", lambda: ctl.kin.update(obs), n),
        ("ssp_outputs", lambda: ssp_outputs(s, st), n),
        ("H-LIP state", lambda: ctl._hlip_state(s), n),
        ("planner step law (desired_steps)", lambda: ctl.planner.desired_steps(*x, ts, ctl.stance), n // 4),
        (
            "planner step rates (desired_step_rates)",
            lambda: ctl.planner.desired_step_rates(*x, ts, ctl.stance, plan),
            n // 4,
        ),
        ("ssp_targets kernel (dispatcher)", lambda: kernels.ssp_targets(*args), n),
        ("ssp_targets kernel (entry point)", lambda: entry(*args), n),
        ("_ssp_targets, whole", lambda: ctl._ssp_targets(s, t), n),
        ("contact rows", lambda: ctl._contact_rows(s, [st]), n),
        ("loop rows", lambda: s.loop_rows(out=ctl._loop_out), n),
        ("QP build (build_qp)", lambda: build_qp(inp, ctl._qp_ws), n),
        ("  its mass solve of the stacked rows", lambda: ctl.kin.solve_mass(Y), n),
        ("QP solve (solver.solve)", lambda: ctl.solver.solve(problem, fallback_tau_nm=ctl.tau_prev), n),
    ]
    if prof is not None:
        rows.insert(2, ("aSLIP stance profile", lambda: prof.stance(gp, ts, 0.84, 0.35), n))
    for name, fn, k in rows:
        print(f"{name:40s} {_cpu_us(fn, k):6.2f} us (thread CPU, best of 3 x {k})")
    print(f"load average (1 min): {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
