"""aSLIP walking experiments: default parameters, the cached gait, re-simulation, walks and sweeps.

The seed's claim (Sec. III-C): one stepping-in-place gait, optimized once, is carried by H-LIP stepping to
P1 and P2 orbits of any velocity with no gain tuning. :func:`walk` runs one walk (stepping in place, then
the command), :func:`sweep` many in parallel (one process per core), :func:`converged` summarises the
last steps.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hlip.aslip.control import DEFAULT_X_MINUS_LEFT, WalkingController
from hlip.aslip.model import ASLIPParams, ConstantLegSpring, Dynamics, LegSpringLike, build_dynamics
from hlip.aslip.sim import HybridSimulator, SimResult, StepRecord
from hlip.aslip.trajopt import (
    Gait,
    TrajOptConfig,
    TrajOptResult,
    default_gait_path,
    load_gait,
    optimize_stepping_in_place,
    swap_legs,
)
from hlip.errors import InvalidParameter
from hlip.interrupts import completed, submit_all, worker_pool

__all__ = [
    "DEFAULT_RAMP",
    "DEFAULT_TIME_AFTER",
    "DEFAULT_T_COMMAND",
    "N_CONVERGED",
    "Converged",
    "WalkResult",
    "converged",
    "default_duration",
    "default_params",
    "dynamics_for",
    "get_gait",
    "resimulate_gait",
    "spring_fingerprint",
    "sweep",
    "walk",
    "window_warnings",
]

DEFAULT_T_COMMAND = 2.0  # [s], stepping in place before the command
DEFAULT_RAMP = 0.3  # [m/s^2], command ramp (a velocity step makes the deadbeat law step backwards hard)
DEFAULT_TIME_AFTER = 10.0  # [s] walked at the command after the ramp
N_CONVERGED = {"p1": 3, "p2": 4}  # steps averaged: P1 the last 3, P2 the last 4 (two of each stance)


def default_params(
    spring: LegSpringLike | None = None,
    mass_kg: float | None = None,
    leg_range_m: tuple[float, float] | None = None,
) -> ASLIPParams:
    """aSLIP parameters: with ``spring`` (e.g. the one identified from a robot model,
    :func:`hlip.robots.cassie.leg_spring.cassie_aslip_params`) its ``mass_kg`` and the leg-length range
    limited to ``leg_range_m`` (where the spring was identified, within [0.5, 1.05] m); without, the
    constant 8000 N/m, 100 N s/m spring and 33.31 kg. The aSLIP knows no robot: a robot spec supplies
    its leg spring."""
    if spring is None:
        return ASLIPParams(spring=ConstantLegSpring())
    lo, hi = leg_range_m if leg_range_m is not None else (0.5, 1.05)
    m = {} if mass_kg is None else {"m": float(mass_kg)}
    return ASLIPParams(spring=spring, leg_min=max(0.5, lo), leg_max=min(1.05, hi), **m)


def spring_fingerprint(params: ASLIPParams) -> dict[str, Any]:
    """Compact description of the model (mass, leg spring sampled at 0.6/0.8/1.0 m, limits) used to
    decide whether a cached gait belongs to ``params``."""
    Ls = (0.6, 0.8, 1.0)
    sp: LegSpringLike = params.spring
    return {
        "m": round(params.m, 6),
        "K": [round(float(sp.stiffness(L)), 3) for L in Ls],
        "D": [round(float(sp.damping(L)), 3) for L in Ls],
        "leg": [params.leg_min, params.leg_max, params.max_leg_accel],
    }


def get_gait(
    params: ASLIPParams | None = None,
    path: str | os.PathLike[str] | None = None,
    *,
    config: TrajOptConfig | None = None,
    reoptimize: bool = False,
    progress: Callable[[str], None] | None = None,
    must_save: bool = False,
) -> tuple[Gait, TrajOptResult | None]:
    """The stepping-in-place gait for ``params`` (default :func:`default_params`): the cached file
    (``path`` or :func:`hlip.aslip.trajopt.default_gait_path`) when it was optimized for the same model
    and settings, else a fresh optimization that is then saved there. Returns ``(gait, result or None
    if cached)``. A failed save is reported on stderr (the cache is optional) unless ``must_save``, when the
    ``OSError`` propagates."""
    P = params if params is not None else default_params()
    C = config if config is not None else TrajOptConfig()
    p = Path(path) if path is not None else default_gait_path()
    fp = spring_fingerprint(P)
    cfg = {k: getattr(C, k) for k in C.__dataclass_fields__}
    if p.exists() and not reoptimize:
        try:
            g = load_gait(p)
            same_cfg = json_equal(g.meta.get("config"), cfg)
            if g.meta.get("model") == fp and same_cfg:
                return g, None
        except InvalidParameter:
            pass
    if progress is not None:
        progress("optimizing the stepping-in-place gait (IPOPT)")
    res = optimize_stepping_in_place(P, C)
    g = Gait(res.gait.ssp, res.gait.dsp, res.gait.mass, res.gait.cost, {**res.gait.meta, "model": fp})
    try:
        g.save(p)
    except OSError as exc:  # read-only cache: still usable
        if must_save:
            raise
        sys.stderr.write(f"hlip: could not cache the gait at {p}: {exc}\n")
    return g, TrajOptResult(
        g,
        res.success,
        res.solve_time_s,
        res.build_time_s,
        res.iterations,
        res.cost,
        res.max_constraint_violation,
        res.status,
    )


def json_equal(a: Any, b: Any) -> bool:
    """Equality after a JSON round trip (tuples and lists compare equal)."""
    import json

    return bool(json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True))


def resimulate_gait(
    gait: Gait, params: ASLIPParams, *, steps: int = 10, dt: float = 1e-3
) -> dict[str, float | bool]:
    """Re-simulate the optimized gait with the hybrid simulator (leg tracking of L^d, swing foot at the
    stance foot, events free) and measure how well it repeats.

    Returns:
        ``defect``: max-norm of ``X(end of step 1) - relabel(X(0))`` [SI units mixed: m, m/s];
        ``defect_pos`` [m] / ``defect_vel`` [m/s]: the same over positions/lengths and rates;
        ``t_ssp_error``, ``t_dsp_error``: event-timed durations minus the optimized ones [s] (step 1);
        ``drift``: the max-norm defect after ``steps`` steps; ``fell``: whether it fell (a bool).
    """
    dyn = dynamics_for(params)
    ctrl = WalkingController(gait, "p1", 0.0, hlip_stepping=False, t_command=math.inf)
    sim = HybridSimulator(dyn, ctrl, dt=dt)
    res = sim.run(gait.initial_state, steps * (gait.t_ssp + gait.t_dsp) * 1.5, record=True, max_steps=steps)
    X0 = gait.initial_state
    out: dict[str, float | bool] = {"fell": bool(res.fell or len(res.steps) < 1)}
    if not res.steps:
        out.update(
            defect=math.inf,
            defect_pos=math.inf,
            defect_vel=math.inf,
            drift=math.inf,
            t_ssp_error=math.inf,
            t_dsp_error=math.inf,
        )
        return out
    assert res.log is not None
    ends = [t for t, kind in res.events if kind == "liftoff"]
    X_at = {t: res.log.X[:, int(np.argmin(np.abs(res.log.t - t)))] for t in (ends[0], ends[-1])}
    d = X_at[ends[0]] - swap_legs(X0)  # one step swaps the legs' roles
    Xn = X_at[ends[-1]]
    targetn = X0 if len(ends) % 2 == 0 else swap_legs(X0)
    s0 = res.steps[0]
    out.update(
        defect=float(np.max(np.abs(d))),
        defect_pos=float(np.max(np.abs(d[[0, 1, 4, 6]]))),
        defect_vel=float(np.max(np.abs(d[[2, 3, 5, 7]]))),
        drift=float(np.max(np.abs(Xn - targetn))),
        t_ssp_error=s0.t_ssp - gait.t_ssp,
        t_dsp_error=s0.t_dsp - gait.t_dsp,
    )
    return out


def default_duration(
    gait: Gait,
    velocity: float,
    *,
    t_command: float = DEFAULT_T_COMMAND,
    ramp: float | None = DEFAULT_RAMP,
    time_after: float = DEFAULT_TIME_AFTER,
) -> float:
    """Walk duration [s]: stepping in place until ``t_command``, the command ramp, then ``time_after``
    [s] at the command (issue 14's evaluation: 10 s after the ramp). ``gait`` is unused (kept for the
    call signature)."""
    del gait
    t_ramp = abs(velocity) / ramp if ramp else 0.0
    return t_command + t_ramp + time_after


@dataclass(frozen=True)
class Converged:
    """Averages over the last ``n`` steps: velocity [m/s], T_SSP, T_DSP [s], step length [m], and the
    relative velocity error ``(v - v^d) / v^d`` (NaN for v^d = 0). ``spread`` [m]: the largest
    peak-to-peak step length among the steps of one stance over the last 8 steps (0 on a converged P1
    or P2 orbit; a few cm when the walk still oscillates)."""

    velocity: float
    t_ssp: float
    t_dsp: float
    step_length: float
    velocity_error: float
    n: int
    spread: float = math.nan


def converged(steps: Sequence[StepRecord], command: float, n: int = 6) -> Converged:
    """Average of the last ``n`` steps (use an even ``n`` so P2's two stances weigh equally)."""
    last = list(steps)[-n:]
    if not last:
        nan = math.nan
        return Converged(nan, nan, nan, nan, nan, 0)
    v = float(np.mean([s.velocity for s in last]))
    err = (v - command) / command if command != 0 else math.nan
    tail = list(steps)[-8:]
    spread = max(float(np.ptp([s.step_length for s in tail if s.stance == k] or [0.0])) for k in (0, 1))
    return Converged(
        v,
        float(np.mean([s.t_ssp for s in last])),
        float(np.mean([s.t_dsp for s in last])),
        float(np.mean([s.step_length for s in last])),
        err,
        len(last),
        spread,
    )


@dataclass
class WalkResult:
    """One walk: the simulation, its command and the converged summary."""

    orbit: str
    velocity: float
    x_minus_left: float
    raibert_kd: float
    sim: SimResult
    summary: Converged
    z0: float
    t_ssp_gait: float
    t_dsp_gait: float
    indexing: str = "touchdown"
    hlip: str = "matched"
    pushoff: str = "vertical"
    warnings: tuple[str, ...] = ()
    swing: str = "vertical"
    x_minus_rule: str = "reach"
    x_minus_left_used: float = math.nan
    timing: str = "realised"
    flow: str = "realised"

    def __repr__(self) -> str:
        c = self.summary
        conv = "not converged"
        if math.isfinite(c.velocity):
            conv = f"converged {c.velocity:.4g} m/s over {c.n} steps"
        if math.isfinite(c.velocity_error):
            conv += f" (error {100 * c.velocity_error:+.2f} %)"
        return (
            f"WalkResult({self.orbit.upper()} at {self.velocity:g} m/s, {conv}, "
            f"{'fell' if self.sim.fell else 'no fall'}, {len(self.sim.steps)} steps)"
        )

    def to_json(self) -> dict[str, Any]:
        s = self.summary
        return {
            "orbit": self.orbit,
            "velocity_command": self.velocity,
            "x_minus_left": self.x_minus_left if self.orbit == "p2" else None,
            "raibert_kd": self.raibert_kd,
            "indexing": self.indexing,
            "hlip_model": self.hlip,
            "pushoff": self.pushoff,
            "swing": self.swing,
            "x_minus_rule": self.x_minus_rule if self.orbit == "p2" else None,
            "x_minus_left_used": _num(self.x_minus_left_used) if self.orbit == "p2" else None,
            "timing": self.timing if self.hlip == "matched" else None,
            "flow": self.flow if self.hlip == "matched" else None,
            "warnings": list(self.warnings),
            "fell": self.sim.fell,
            "fall_reason": self.sim.reason or None,
            "duration_s": self.sim.t_final,
            "realtime_factor": self.sim.real_time_factor,
            "hlip": {"z0": self.z0, "t_ssp": self.t_ssp_gait, "t_dsp": self.t_dsp_gait},
            "converged": {
                "velocity": _num(s.velocity),
                "velocity_error": _num(s.velocity_error),
                "t_ssp": _num(s.t_ssp),
                "t_dsp": _num(s.t_dsp),
                "step_length": _num(s.step_length),
                "step_length_spread": _num(s.spread),
                "steps_averaged": s.n,
            },
            "steps": [
                {
                    "t": st.t,
                    "t_ssp": st.t_ssp,
                    "t_dsp": st.t_dsp,
                    "step_length": st.step_length,
                    "velocity": st.velocity,
                    "stance": "left" if st.stance == 0 else "right",
                }
                for st in self.sim.steps
            ],
        }


def _num(x: float) -> float | None:
    return None if not math.isfinite(x) else float(x)


def walk(
    gait: Gait,
    params: ASLIPParams,
    orbit: str = "p1",
    velocity: float = 0.0,
    *,
    x_minus_left: float = DEFAULT_X_MINUS_LEFT,
    duration: float | None = None,
    t_command: float = DEFAULT_T_COMMAND,
    ramp: float | None = DEFAULT_RAMP,
    raibert_kd: float = 0.0,
    indexing: str = "touchdown",
    hlip: str = "matched",
    pushoff: str = "vertical",
    swing: str = "vertical",
    x_minus_rule: str = "reach",
    timing: str = "realised",
    flow: str = "realised",
    record: bool = True,
    dt: float = 1e-3,
    n_converged: int | None = None,
    progress: Callable[[float], None] | None = None,
) -> WalkResult:
    """Step in place until ``t_command`` [s], then walk at ``velocity`` [m/s] (ramped at ``ramp``
    [m/s^2]) with the H-LIP P1 or P2 stepping, for ``duration`` [s] (default
    :func:`default_duration`: 10 s after the ramp). ``hlip``, ``pushoff``, ``swing``, ``x_minus_rule``,
    ``timing``, ``flow``: see
    :class:`hlip.aslip.control.WalkingController`; the summary averages the last ``n_converged`` steps
    (default :data:`N_CONVERGED`)."""
    if orbit not in ("p1", "p2"):
        raise InvalidParameter("orbit", orbit, "'p1' or 'p2'")
    if not (math.isfinite(velocity) and abs(velocity) <= 2.0):
        raise InvalidParameter("velocity", velocity, "finite, |v| <= 2 m/s")
    T = default_duration(gait, velocity, t_command=t_command, ramp=ramp) if duration is None else duration
    if not (math.isfinite(T) and T > 0):
        raise InvalidParameter("duration", duration, "> 0 s")
    ctrl = WalkingController(
        gait,
        orbit,
        velocity,
        x_minus_left=x_minus_left,
        t_command=t_command,
        ramp=ramp,
        raibert_kd=raibert_kd,
        indexing=indexing,
        hlip=hlip,
        pushoff=pushoff,
        swing=swing,
        x_minus_rule=x_minus_rule,
        timing=timing,
        flow=flow,
        g=params.g,
    )
    sim = HybridSimulator(dynamics_for(params), ctrl, dt=dt)
    res = sim.run(gait.initial_state, T, record=record, progress=progress)
    steps = [s for s in res.steps if s.t >= t_command]
    n = N_CONVERGED[orbit] if n_converged is None else n_converged
    summary = converged(steps, velocity, n) if not res.fell else converged([], velocity)
    warnings = () if res.fell else window_warnings(gait, velocity, steps, n, t_command, ramp)
    return WalkResult(
        orbit,
        velocity,
        x_minus_left,
        raibert_kd,
        res,
        summary,
        ctrl.hlip.z0,
        ctrl.hlip.t_ssp,
        ctrl.hlip.t_dsp,
        indexing,
        hlip,
        pushoff,
        warnings,
        swing,
        x_minus_rule,
        ctrl.p2_boundary(velocity) if orbit == "p2" else math.nan,
        timing,
        flow,
    )


def window_warnings(
    gait: Gait,
    velocity: float,
    steps: Sequence[StepRecord],
    n: int,
    t_command: float = DEFAULT_T_COMMAND,
    ramp: float | None = DEFAULT_RAMP,
) -> tuple[str, ...]:
    """Why the converged values of a walk are not converged ones: fewer than ``n`` steps after the
    command, or some of the last ``n`` steps begun before the command reached ``velocity`` (at
    ``t_command + |velocity| / ramp`` [s]). Empty when the averaging window is whole."""
    t_full = t_command + (abs(velocity) / ramp if ramp else 0.0)
    last = list(steps)[-n:]
    settled = sum(1 for s in last if s.t >= t_full)
    if len(last) == n and settled == n:
        return ()
    need = default_duration(gait, velocity, t_command=t_command, ramp=ramp)
    return (
        f"run too short for its averaging window: the converged values average the last {n} steps, "
        f"but only {settled} of {len(last)} began after the command reached {velocity:g} m/s at "
        f"t = {t_full:.2f} s; simulate at least {need:.1f} s (the default duration)",
    )


_DYN_CACHE: dict[Any, Dynamics] = {}


def dynamics_for(params: ASLIPParams) -> Dynamics:
    """:func:`hlip.aslip.model.build_dynamics` memoized per (hashable) parameter set."""
    try:
        key: Any = hash(params) and params
    except TypeError:
        return build_dynamics(params)
    dyn = _DYN_CACHE.get(key)
    if dyn is None:
        dyn = _DYN_CACHE[key] = build_dynamics(params)
    return dyn


def _walk_job(args: tuple[Gait, ASLIPParams, dict[str, Any]]) -> WalkResult:
    gait, params, kw = args
    return walk(gait, params, **kw)


def sweep(
    gait: Gait,
    params: ASLIPParams,
    jobs: Sequence[dict[str, Any]],
    *,
    processes: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[WalkResult]:
    """Run :func:`walk` for each keyword dict in ``jobs`` on all local cores (``processes`` workers,
    default ``os.cpu_count()``); results in the order of ``jobs``."""
    n = processes if processes is not None else (os.cpu_count() or 1)
    payload = [(gait, params, dict(j)) for j in jobs]
    if n <= 1 or len(payload) <= 1:
        out = []
        for i, p in enumerate(payload):
            out.append(_walk_job(p))
            if progress is not None:
                progress(f"walk {i + 1}/{len(payload)} done")
        return out
    results: list[WalkResult] = []
    with worker_pool(min(n, len(payload))) as ex:
        for i, fut in enumerate(completed(submit_all(ex, _walk_job, [(p,) for p in payload]))):
            r = fut.result()
            results.append(r)
            if progress is not None:
                progress(f"walk {i + 1}/{len(payload)} done")
    return results
