"""``hlip aslip ...``: the aSLIP layer of the command line (seed Sec. III).

* ``hlip aslip optimize [--out FILE] [--json]`` -- optimize the stepping-in-place gait (IPOPT), save it
  (default ``~/.cache/hlip/aslip_gait.json``) and re-simulate it with the hybrid simulator.
* ``hlip aslip walk --orbit p1|p2 --velocity V [--x-minus X] [--duration S] [--gait FILE] [--json]`` --
  step in place, then walk at V with H-LIP stepping; each step's velocity is its mean forward velocity.
* ``hlip aslip sweep [--orbit p1|p2] --velocities A:B:STEP [--json]`` -- one walk per velocity, in
  parallel on all cores, and the converged T_SSP, step length and velocity error.

Without ``--gait`` the cached gait is reused when it was optimized for the same model, else it is
optimized (about a second). Progress goes to stderr; bad input exits 2 with one line.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from hlip.apps.cli_common import MAX_SIM_TIME_S, bounded_float, emit
from hlip.aslip.trajopt import Gait, load_gait
from hlip.robots.cassie.leg_spring import SPRINGS

__all__ = ["parse_velocity_range", "register"]

MAX_DURATION = MAX_SIM_TIME_S  # [s]
MAX_SPEED = 2.0  # [m/s]
_X_MINUS_HELP = "P2 left pre-impact position [m] (default 0.05; the seed's value is -0.05)"
_SPRING_HELP = (
    "leg spring: K(L), D(L) identified from the Cassie model (identified, default; needs MENAGERIE_ROOT "
    "or the download) or the constant 8000 N/m, 100 N s/m one (constant)"
)
_INDEXING_HELP = (
    "leg references indexed by the time in the step, the DSP's push-off leg from touchdown (touchdown, "
    "default), all by the time in the step (step) or in the domain (domain)"
)
_FLOW_HELP = (
    "step-to-step flow the matched stepping law predicts with: each stance's last realised SSP and DSP "
    "(lam^2 = F/(m r) of its legs; realised, default) or the gait's (gait); --hlip matched only"
)
_HLIP_HELP = "stepping model: the aSLIP map linearised about the gait (default) or the gait's H-LIP"
_PUSHOFF_HELP = "DSP trailing leg tracks its vertical length (default) or its actuated length"
_SWING_HELP = (
    "swing leg (and the DSP's leading leg) tracks its vertical extent, touching down where the gait's "
    "length reaches the ground below the mass (default), or its actuated length"
)
_TIMING_HELP = (
    "durations the matched stepping law predicts with: each stance's last realised T_SSP and T_DSP "
    "(realised, default) or the gait's (gait); --hlip matched only"
)
_X_MINUS_RULE_HELP = (
    "P2 boundary: moved toward P1 just enough for the orbit to stay within the leg's reach "
    "(reach, default) or used as given (fixed)"
)


def _real(text: str, valid: str, lo: float = -math.inf, hi: float = math.inf) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}") from None
    if not (math.isfinite(v) and lo <= v <= hi):
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}")
    return v


def _velocity(text: str) -> float:
    return _real(text, f"a number in [-{MAX_SPEED}, {MAX_SPEED}] m/s", -MAX_SPEED, MAX_SPEED)


def _x_minus(text: str) -> float:
    return _real(text, "a number in [-0.3, 0.3] m", -0.3, 0.3)


_duration = bounded_float(0.0, MAX_DURATION, "s", open_lo=True)


def _kd(text: str) -> float:
    return _real(text, "a number in [-1, 1] s", -1.0, 1.0)


def parse_velocity_range(text: str) -> list[float]:
    """``A:B:STEP`` (inclusive of B up to rounding) or a comma list ``v1,v2,...`` [m/s]."""
    valid = f"A:B:STEP with 0 < STEP and A <= B, or v1,v2,... (each in [-{MAX_SPEED}, {MAX_SPEED}] m/s)"
    try:
        if ":" in text:
            a, b, st = (float(p) for p in text.split(":"))
            if not (all(math.isfinite(x) for x in (a, b, st)) and st > 0 and a <= b):
                raise ValueError
            n = math.floor((b - a) / st + 1e-9) + 1
            if n > 200:
                raise ValueError
            vals = [round(a + i * st, 10) for i in range(n)]
        else:
            vals = [float(p) for p in text.split(",") if p.strip()]
        if not vals or not all(math.isfinite(v) and abs(v) <= MAX_SPEED for v in vals):
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}") from None
    return vals


def _progress(msg: str) -> None:
    sys.stderr.write(f"hlip aslip: {msg}\n")
    sys.stderr.flush()


def _gait(args: argparse.Namespace) -> tuple[Gait, Any]:
    from hlip.aslip.walking import get_gait
    from hlip.robots.cassie.leg_spring import cassie_aslip_params

    params = cassie_aslip_params(args.spring)
    if getattr(args, "gait", None):
        return load_gait(args.gait), params
    gait, _ = get_gait(params, progress=_progress)
    return gait, params


def _cmd_optimize(args: argparse.Namespace) -> int:
    from hlip.aslip.walking import get_gait, resimulate_gait
    from hlip.cli_outputs import check_output_file
    from hlip.robots.cassie.leg_spring import cassie_aslip_params

    out = check_output_file(args.out if args.out else _default_path(), "--out")
    params = cassie_aslip_params(args.spring)
    gait, res = get_gait(params, out, reoptimize=True, progress=_progress, must_save=True)
    assert res is not None
    resim = resimulate_gait(gait, params)
    payload = {
        "spring": args.spring,
        "success": bool(res.success),
        "status": res.status,
        "solve_time_s": res.solve_time_s,
        "build_time_s": res.build_time_s,
        "iterations": res.iterations,
        "cost": res.cost,
        "max_constraint_violation": res.max_constraint_violation,
        "t_ssp": gait.t_ssp,
        "t_dsp": gait.t_dsp,
        "z0": gait.z0,
        "velocity": float((gait.dsp.X[0, -1] - gait.ssp.X[0, 0]) / (gait.t_ssp + gait.t_dsp)),
        "resimulation": resim,
        "mass": gait.mass,
        "path": str(out),
    }

    def text() -> str:
        return (
            f"success {payload['success']} ({res.status}), {res.iterations} iterations, "
            f"solve {res.solve_time_s:.2f} s, cost {res.cost:.3f}\n"
            f"T_SSP {gait.t_ssp:.4f} s, T_DSP {gait.t_dsp:.4f} s, z0 {gait.z0:.4f} m\n"
            f"re-simulation defect {resim['defect']:.2e} (positions {resim['defect_pos']:.1e} m, "
            f"rates {resim['defect_vel']:.1e} m/s)\nsaved to {payload['path']}"
        )

    emit(payload, args.json, text)
    return 0 if res.success else 1


def _default_path() -> Any:
    from hlip.aslip.trajopt import default_gait_path

    return default_gait_path()


def _cmd_walk(args: argparse.Namespace) -> int:
    from hlip.aslip.walking import walk

    gait, params = _gait(args)
    kw: dict[str, Any] = {
        "x_minus_left": args.x_minus,
        "duration": args.duration,
        "raibert_kd": args.kd,
        "indexing": args.indexing,
        "hlip": args.hlip,
        "pushoff": args.pushoff,
        "swing": args.swing,
        "x_minus_rule": args.x_minus_rule,
        "timing": args.timing,
        "flow": args.flow,
    }
    if args.duration is not None and args.duration > 30:
        kw["progress"] = lambda t: _progress(f"t = {t:.0f} s")
    r = walk(gait, params, args.orbit, args.velocity, record=False, **kw)
    for w in r.warnings:
        sys.stderr.write(f"hlip: warning: {w}\n")
    payload = {"spring": args.spring, **r.to_json()}

    def text() -> str:
        c = payload["converged"]
        lines = [
            f"{args.orbit.upper()} walk at v^d = {args.velocity} m/s: "
            f"{'FELL (' + str(r.sim.reason) + ')' if r.sim.fell else 'no fall'}, {len(r.sim.steps)} steps"
        ]
        if c["velocity"] is not None:
            err = c["velocity_error"]
            lines.append(
                ("converged" if not r.warnings else "NOT converged (run too short), last-steps")
                + f" velocity {c['velocity']:.4f} m/s"
                + (f" (error {100 * err:+.2f} %)" if err is not None else "")
                + f", T_SSP {c['t_ssp']:.4f} s, step length {c['step_length']:.4f} m"
            )
        return "\n".join(lines)

    emit(payload, args.json, text)
    return 1 if r.sim.fell else 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from hlip.aslip.walking import sweep

    gait, params = _gait(args)
    jobs = [
        {
            "orbit": args.orbit,
            "velocity": v,
            "x_minus_left": args.x_minus,
            "indexing": args.indexing,
            "hlip": args.hlip,
            "pushoff": args.pushoff,
            "swing": args.swing,
            "x_minus_rule": args.x_minus_rule,
            "timing": args.timing,
            "flow": args.flow,
            "record": False,
        }
        for v in args.velocities
    ]
    _progress(f"{len(jobs)} walks on all cores")
    res = sweep(gait, params, jobs, progress=_progress)
    rows = []
    for r in res:
        c = r.summary
        rows.append(
            {
                "velocity_command": r.velocity,
                "fell": r.sim.fell,
                "velocity": _f(c.velocity),
                "velocity_error": _f(c.velocity_error),
                "t_ssp": _f(c.t_ssp),
                "t_dsp": _f(c.t_dsp),
                "step_length": _f(c.step_length),
                "step_length_spread": _f(c.spread),
                "x_minus_left_used": _f(r.x_minus_left_used) if args.orbit == "p2" else None,
            }
        )
    errs = [abs(r["velocity_error"]) for r in rows if r["velocity_error"] is not None]
    payload = {
        "spring": args.spring,
        "orbit": args.orbit,
        "x_minus_left": args.x_minus if args.orbit == "p2" else None,
        "indexing": args.indexing,
        "hlip_model": args.hlip,
        "pushoff": args.pushoff,
        "swing": args.swing,
        "x_minus_rule": args.x_minus_rule if args.orbit == "p2" else None,
        "timing": args.timing if args.hlip == "matched" else None,
        "flow": args.flow if args.hlip == "matched" else None,
        "hlip": {"z0": gait.z0, "t_ssp": gait.t_ssp, "t_dsp": gait.t_dsp},
        "results": rows,
        "max_abs_velocity_error": max(errs) if errs else None,
        "any_fell": any(r["fell"] for r in rows),
    }

    def text() -> str:
        head = f"{'v^d':>6} {'fell':>5} {'v':>8} {'err %':>7} {'T_SSP':>7} {'l':>7} {'spread':>7}"
        body = [
            f"{r['velocity_command']:6.2f} {r['fell']!s:>5} "
            + " ".join(
                _cell(r[k], 100.0 if k == "velocity_error" else 1.0)
                for k in ("velocity", "velocity_error", "t_ssp", "step_length", "step_length_spread")
            )
            for r in rows
        ]
        return "\n".join([head, *body])

    emit(payload, args.json, text)
    return 1 if payload["any_fell"] else 0


def _cell(x: Any, scale: float) -> str:
    return "   n/a " if x is None else f"{scale * float(x):7.4f}"


def _f(x: float) -> float | None:
    return None if not np.isfinite(x) else float(x)


def _add_walking_options(p: Any) -> None:
    """The options ``walk`` and ``sweep`` share: the gait, the controller's choices, ``--json``."""
    p.add_argument("--x-minus", type=_x_minus, default=0.05, help=_X_MINUS_HELP)
    p.add_argument("--gait", default=None, help="gait JSON (default: cached or optimized)")
    p.add_argument(
        "--indexing", choices=("touchdown", "step", "domain"), default="touchdown", help=_INDEXING_HELP
    )
    p.add_argument("--hlip", choices=("matched", "gait"), default="matched", help=_HLIP_HELP)
    p.add_argument("--pushoff", choices=("vertical", "length"), default="vertical", help=_PUSHOFF_HELP)
    p.add_argument("--swing", choices=("vertical", "length"), default="vertical", help=_SWING_HELP)
    p.add_argument("--x-minus-rule", choices=("reach", "fixed"), default="reach", help=_X_MINUS_RULE_HELP)
    p.add_argument("--timing", choices=("realised", "gait"), default="realised", help=_TIMING_HELP)
    p.add_argument("--flow", choices=("realised", "gait"), default="realised", help=_FLOW_HELP)
    p.add_argument("--spring", choices=SPRINGS, default="identified", help=_SPRING_HELP)
    p.add_argument("--json", action="store_true", help="print JSON")


def register(subparsers: Any) -> None:
    """Add ``hlip aslip {optimize, walk, sweep}``."""
    p = subparsers.add_parser("aslip", help="aSLIP walking via H-LIP stepping (seed Sec. III)")
    sub = p.add_subparsers(dest="aslip_command", metavar="SUBCOMMAND", parser_class=type(p))
    sub.required = True

    o = sub.add_parser("optimize", help="optimize the stepping-in-place gait and re-simulate it")
    o.add_argument("--out", default=None, help="gait JSON to write (default ~/.cache/hlip/aslip_gait.json)")
    o.add_argument("--spring", choices=SPRINGS, default="identified", help=_SPRING_HELP)
    o.add_argument("--json", action="store_true", help="print JSON")
    o.set_defaults(func=_cmd_optimize)

    w = sub.add_parser("walk", help="step in place, then walk at --velocity with H-LIP stepping")
    w.add_argument("--orbit", choices=("p1", "p2"), default="p1")
    w.add_argument("--velocity", type=_velocity, required=True, help="commanded velocity [m/s]")
    w.add_argument(
        "--duration",
        type=_duration,
        default=None,
        help="simulated time [s] (default: the command, its ramp and 24 steps)",
    )
    w.add_argument("--kd", type=_kd, default=0.0, help="Raibert-style derivative gain K_d [s]")
    _add_walking_options(w)
    w.set_defaults(func=_cmd_walk)

    s = sub.add_parser("sweep", help="converged walking over a range of commanded velocities")
    s.add_argument("--orbit", choices=("p1", "p2"), default="p1")
    s.add_argument(
        "--velocities",
        type=parse_velocity_range,
        default=parse_velocity_range("0.1:0.9:0.1"),
        help="A:B:STEP or v1,v2,... [m/s] (default 0.1:0.9:0.1)",
    )
    _add_walking_options(s)
    s.set_defaults(func=_cmd_sweep)
