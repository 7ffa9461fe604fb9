"""Speed of the aSLIP hybrid simulator, side by side with a plain ``scipy.integrate.solve_ivp`` baseline.

The same walk (the optimized stepping-in-place gait, P1 H-LIP stepping, command ramped to ``--velocity``
after 2 s) is simulated by

* ``HybridSimulator`` with the compiled (C code generated) RK4 chunks, 1 ms ticks, event refinement;
* ``HybridSimulator`` on CasADi's virtual machine (no code generation);
* ``simulate_reference``: ``solve_ivp`` (RK45, rtol 1e-8) per domain with terminal events and the
  controller evaluated continuously in the right-hand side (the same model functions).

It prints the real-time factors (simulated / wall seconds, best of ``--repeat``), their ratio and how far
the baseline's steps are from the simulator's (T_SSP, T_DSP, step length of the steps both completed).
The optimization (solve time, iterations) is timed too. Runs on one core.

Usage: ``python benchmarks/bench_aslip.py [--duration 8] [--baseline-duration 2.5] [--velocity 0.5]
[--repeat 3] [--json]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from typing import Any

from hlip.aslip.control import WalkingController
from hlip.aslip.model import build_dynamics
from hlip.aslip.sim import HybridSimulator, SimResult, simulate_reference
from hlip.aslip.trajopt import optimize_stepping_in_place
from hlip.aslip.walking import resimulate_gait
from hlip.robots.cassie.leg_spring import cassie_aslip_params

__all__ = ["main", "run_benchmarks"]


def _controller(gait: Any, v: float) -> WalkingController:
    return WalkingController(gait, "p1", v, t_command=2.0, ramp=0.3)


def _best(fn: Any, repeat: int) -> SimResult:
    best: SimResult | None = None
    for _ in range(repeat):
        r = fn()
        if best is None or r.wall_time_s < best.wall_time_s:
            best = r
    assert best is not None
    return best


def run_benchmarks(duration: float, baseline_duration: float, velocity: float, repeat: int) -> dict[str, Any]:
    params = cassie_aslip_params()
    t0 = time.perf_counter()
    opt = optimize_stepping_in_place(params)
    opt_wall = time.perf_counter() - t0
    gait = opt.gait
    resim = resimulate_gait(gait, params)
    X0 = gait.initial_state
    dyn_c = build_dynamics(params, compile=True)
    dyn_vm = build_dynamics(params, compile=False)
    compiled = _best(
        lambda: HybridSimulator(dyn_c, _controller(gait, velocity)).run(X0, duration, record=False), repeat
    )
    vm = _best(
        lambda: HybridSimulator(dyn_vm, _controller(gait, velocity)).run(X0, duration, record=False), repeat
    )
    base = simulate_reference(
        dyn_vm, _controller(gait, velocity), X0, baseline_duration, rtol=1e-8, atol=1e-10
    )
    n = min(len(base.steps), len(compiled.steps))
    diff = (
        {
            k: float(
                max(
                    abs(getattr(a, k) - getattr(b, k))
                    for a, b in zip(base.steps[:n], compiled.steps[:n], strict=True)
                )
            )
            for k in ("t_ssp", "t_dsp", "step_length")
        }
        if n
        else {}
    )
    return {
        "machine": {
            "python": platform.python_version(),
            "cpu_count": os.cpu_count(),
            "platform": platform.platform(),
        },
        "trajopt": {
            "success": opt.success,
            "solve_time_s": opt.solve_time_s,
            "build_time_s": opt.build_time_s,
            "wall_s": opt_wall,
            "iterations": opt.iterations,
            "cost": opt.cost,
        },
        "resimulation": resim,
        "walk": {"orbit": "p1", "velocity": velocity, "steps": len(compiled.steps), "fell": compiled.fell},
        "simulator_compiled": {
            "sim_s": compiled.t_final,
            "wall_s": compiled.wall_time_s,
            "real_time_factor": compiled.real_time_factor,
        },
        "simulator_vm": {
            "sim_s": vm.t_final,
            "wall_s": vm.wall_time_s,
            "real_time_factor": vm.real_time_factor,
        },
        "solve_ivp_baseline": {
            "sim_s": base.t_final,
            "wall_s": base.wall_time_s,
            "real_time_factor": base.real_time_factor,
            "steps_compared": n,
            "max_step_differences": diff,
        },
        "ratio_compiled_over_baseline": compiled.real_time_factor / base.real_time_factor,
        "ratio_vm_over_baseline": vm.real_time_factor / base.real_time_factor,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=8.0, help="simulated seconds of the walk")
    ap.add_argument("--baseline-duration", type=float, default=2.5, help="simulated seconds for solve_ivp")
    ap.add_argument("--velocity", type=float, default=0.5, help="commanded velocity [m/s]")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    r = run_benchmarks(a.duration, a.baseline_duration, a.velocity, a.repeat)
    if a.json:
        print(json.dumps(r, indent=2))
        return 0
    t = r["trajopt"]
    print(
        f"trajopt: success {t['success']}, IPOPT {t['solve_time_s']:.2f} s ({t['iterations']} iterations), "
        f"build {t['build_time_s']:.2f} s, cost {t['cost']:.2f}"
    )
    rs = r["resimulation"]
    print(
        f"re-simulation defect after one step: {rs['defect']:.2e} (positions {rs['defect_pos']:.1e} m, "
        f"rates {rs['defect_vel']:.1e} m/s), T_SSP error {rs['t_ssp_error']:+.1e} s"
    )
    print(f"walk P1 {a.velocity} m/s: {r['walk']['steps']} steps, fell {r['walk']['fell']}")
    for key, name in (
        ("simulator_compiled", "HybridSimulator (compiled)"),
        ("simulator_vm", "HybridSimulator (VM)"),
        ("solve_ivp_baseline", "solve_ivp baseline"),
    ):
        s = r[key]
        rtf = s["real_time_factor"]
        print(f"{name:28s} {s['sim_s']:6.2f} s simulated in {s['wall_s']:7.3f} s: {rtf:8.1f}x real time")
    print(
        f"ratio compiled / baseline: {r['ratio_compiled_over_baseline']:.0f}x; "
        f"VM / baseline: {r['ratio_vm_over_baseline']:.0f}x"
    )
    d = r["solve_ivp_baseline"]["max_step_differences"]
    if d:
        print(
            f"baseline vs simulator over {r['solve_ivp_baseline']['steps_compared']} steps: "
            f"max |dT_SSP| {d['t_ssp']:.1e} s, |dT_DSP| {d['t_dsp']:.1e} s, |dl| {d['step_length']:.1e} m"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
