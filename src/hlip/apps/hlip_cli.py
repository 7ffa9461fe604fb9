"""``hlip orbit`` and ``hlip stabilize``: the H-LIP layer of the command line (seed Sec. II).

* ``hlip orbit p1 --velocity V`` -- the unique P1 orbit of average velocity V (Theorem 1.1, Eq. 9).
* ``hlip orbit p2 --velocity V [--x-minus X | --step-asymmetry W]`` -- a P2 orbit (Theorem 1.2, Prop. 1.4
  with the corrected Eq. 12).
* ``hlip stabilize p1|p2 --velocity V --x0 X0 --v0 V0 [--gain deadbeat|K] [--steps N]`` -- the seed's
  stepping laws (Eq. 13 for P1, Eq. 19 for P2) iterated on the step-to-step map from a pre-impact
  state.

Every command accepts the model parameters ``--z0 --t-ssp --t-dsp --g`` and ``--json``. States are
``x`` = COM minus stance-foot position [m] and ``v`` = COM velocity [m/s]; ``pre_impact`` is the end of
the SSP, ``post_impact`` the start of the SSP (after the support switch). Documented in docs/cli.md.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

import numpy as np

from hlip.apps.cli_common import emit, nonnegative_float, positive_float, real_number
from hlip.errors import InvalidParameter, SimulationError
from hlip.orbits import BoundaryStates, P1Orbit, P2Orbit, Stance, p1_orbit, p2_orbit, p2_orbit_from_step_width
from hlip.params import DEFAULT_G, DEFAULT_T_DSP, DEFAULT_T_SSP, DEFAULT_Z0, HLIPParams
from hlip.simulation import rollout
from hlip.stepping import P1Stepping, P2Stepping, SteppingController

__all__ = ["MAX_STEPS", "gain_arg", "params_from_args", "register", "steps_arg"]

MAX_STEPS = 100_000
MAX_ABS = 1e6  # bound on |state|, |velocity|, |gain| arguments (far outside any walking gait)


def _number(text: str) -> float:
    valid = f"a finite real number in [-{MAX_ABS:g}, {MAX_ABS:g}]"
    value = real_number(text, valid)
    if abs(value) > MAX_ABS:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}")
    return value


def gain_arg(text: str) -> float | str:
    """argparse type of ``--gain``: the word ``deadbeat`` or a finite real number [s]."""
    if text.strip().lower() == "deadbeat":
        return "deadbeat"
    valid = f"'deadbeat' or a finite real number in [-{MAX_ABS:g}, {MAX_ABS:g}]"
    value = real_number(text, valid)
    if abs(value) > MAX_ABS:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}")
    return value


def steps_arg(text: str) -> int:
    """argparse type of ``--steps``: an integer in [0, MAX_STEPS]."""
    valid = f"an integer in [0, {MAX_STEPS}]"
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}") from None
    if not 0 <= value <= MAX_STEPS:
        raise argparse.ArgumentTypeError(f"invalid value {text!r}: must be {valid}")
    return value


def _params_parent() -> argparse.ArgumentParser:
    parent = argparse.ArgumentParser(add_help=False)
    group = parent.add_argument_group("H-LIP parameters")
    group.add_argument(
        "--z0", type=positive_float, default=DEFAULT_Z0, help=f"COM height z0 [m], > 0 (default {DEFAULT_Z0})"
    )
    group.add_argument(
        "--t-ssp",
        type=positive_float,
        default=DEFAULT_T_SSP,
        help=f"single-support duration T_SSP [s], > 0 (default {DEFAULT_T_SSP})",
    )
    group.add_argument(
        "--t-dsp",
        type=nonnegative_float,
        default=DEFAULT_T_DSP,
        help=f"double-support duration T_DSP [s], >= 0 (default {DEFAULT_T_DSP})",
    )
    group.add_argument(
        "--g", type=positive_float, default=DEFAULT_G, help=f"gravity g [m/s^2], > 0 (default {DEFAULT_G})"
    )
    parent.add_argument("--json", action="store_true", help="print one JSON document on stdout")
    return parent


def params_from_args(args: argparse.Namespace) -> HLIPParams:
    """HLIPParams from the ``--z0 --t-ssp --t-dsp --g`` options (validated by HLIPParams)."""
    return HLIPParams(z0=args.z0, t_ssp=args.t_ssp, t_dsp=args.t_dsp, g=args.g)


def _check_finite(payload: Any, what: str) -> None:
    """Raise InvalidParameter if any number in ``payload`` is inf or nan (inputs out of numeric range)."""

    def walk(obj: Any) -> bool:
        if isinstance(obj, dict):
            return all(walk(v) for v in obj.values())
        if isinstance(obj, list | tuple):
            return all(walk(v) for v in obj)
        return not isinstance(obj, float) or math.isfinite(obj)

    if not walk(payload):
        raise InvalidParameter(what, "inputs", "a combination whose results are finite floats")


def _state(x: float, v: float) -> dict[str, float]:
    return {"x": float(x), "v": float(v)}


def _stance_json(b: BoundaryStates) -> dict[str, Any]:
    return {
        "pre_impact": _state(b.x_pre, b.v_pre),
        "post_impact": _state(b.x_post, b.v_post),
        "step_length": float(b.step_length),
    }


def _params_json(p: HLIPParams) -> dict[str, float]:
    return {"z0": p.z0, "t_ssp": p.t_ssp, "t_dsp": p.t_dsp, "g": p.g}


def p1_payload(orbit: P1Orbit) -> dict[str, Any]:
    """JSON document of a P1 orbit (keys documented in docs/cli.md)."""
    p, b = orbit.params, orbit.states
    return {
        "orbit": "p1",
        "params": _params_json(p),
        "lambda": p.lam,
        "sigma1": p.sigma1,
        "sigma2": p.sigma2,
        "velocity": orbit.velocity,
        "pre_impact": _state(b.x_pre, b.v_pre),
        "post_impact": _state(b.x_post, b.v_post),
        "step_length": b.step_length,
        "orbital_energy": b.v_pre**2 - p.lam**2 * b.x_pre**2,
    }


def p2_payload(orbit: P2Orbit) -> dict[str, Any]:
    """JSON document of a P2 orbit (keys documented in docs/cli.md)."""
    p = orbit.params
    return {
        "orbit": "p2",
        "params": _params_json(p),
        "lambda": p.lam,
        "sigma1": p.sigma1,
        "sigma2": p.sigma2,
        "d2": orbit.d2,
        "velocity": orbit.velocity,
        "step_asymmetry": orbit.step_width,
        "left": _stance_json(orbit.left),
        "right": _stance_json(orbit.right),
    }


def _fmt_state(s: dict[str, float]) -> str:
    return f"x = {s['x']:+.6f} m, v = {s['v']:+.6f} m/s"


def _p1_text(d: dict[str, Any]) -> str:
    return "\n".join(
        [
            f"P1 orbit, average velocity {d['velocity']:+.6g} m/s",
            f"  lambda = {d['lambda']:.6f} 1/s, sigma1 = {d['sigma1']:.6f} 1/s, "
            f"sigma2 = {d['sigma2']:.6f} 1/s",
            f"  pre-impact  (end of SSP):   {_fmt_state(d['pre_impact'])}",
            f"  post-impact (start of SSP): {_fmt_state(d['post_impact'])}",
            f"  step length: {d['step_length']:+.6f} m",
        ]
    )


def _p2_text(d: dict[str, Any]) -> str:
    lines = [
        f"P2 orbit, average velocity {d['velocity']:+.6g} m/s",
        f"  lambda = {d['lambda']:.6f} 1/s, sigma2 = {d['sigma2']:.6f} 1/s, d2 = {d['d2']:+.6f} m/s",
    ]
    for side in ("left", "right"):
        s = d[side]
        lines += [
            f"  {side} stance:",
            f"    pre-impact  (end of SSP):   {_fmt_state(s['pre_impact'])}",
            f"    post-impact (start of SSP): {_fmt_state(s['post_impact'])}",
            f"    step length: {s['step_length']:+.6f} m",
        ]
    return "\n".join(lines)


def _cmd_orbit(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    payload: dict[str, Any]
    try:
        if args.orbit == "p1":
            payload = p1_payload(p1_orbit(params, args.velocity))
        elif args.step_width is not None:
            payload = p2_payload(p2_orbit_from_step_width(params, args.velocity, args.step_width))
        else:
            payload = p2_payload(
                p2_orbit(params, args.velocity, 0.0 if args.x_minus is None else args.x_minus)
            )
    except (OverflowError, ZeroDivisionError):
        payload = {"overflow": math.inf}
    _check_finite(payload, f"{args.orbit.upper()} orbit")
    emit(payload, args.json, lambda: (_p1_text if args.orbit == "p1" else _p2_text)(payload))
    return 0


def _controller(params: HLIPParams, args: argparse.Namespace) -> SteppingController:
    if args.orbit == "p1":
        return P1Stepping(params, args.velocity, args.gain)
    return P2Stepping(params, args.velocity, args.x_minus, args.gain)


def _cmd_stabilize(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    ctrl = _controller(params, args)
    gain = float(ctrl.gain)  # type: ignore[attr-defined]
    lo, hi = params.gain_range
    if not lo < gain < hi:
        sys.stderr.write(
            f"hlip: warning: gain K = {gain:.6g} s is outside the stabilizing range ({lo:g}, {hi:.6g}) s "
            "(Eq. 14); the step-to-step error does not converge\n"
        )
    with np.errstate(over="ignore", invalid="ignore"):
        roll = rollout(params, args.x0, args.v0, ctrl, args.steps)
    finite = np.isfinite(roll.x) & np.isfinite(roll.v) & np.isfinite(roll.step_length)
    if not finite.all():
        k = int(np.argmin(finite))
        raise SimulationError(
            f"the state overflowed to infinity at step {k} (gain {gain:.6g} s diverges); use fewer --steps"
        )
    factor = 1.0 - gain * params.lam * math.sinh(params.lam * params.t_ssp)
    if args.orbit == "p2":  # Theorem 2.2: the P2 velocity error changes sign every step
        factor = 0.0 - factor
    target = {
        Stance(s).name.lower(): _state(*ctrl.desired_pre_impact(Stance(s)))
        for s in (Stance.LEFT, Stance.RIGHT)
    }
    payload: dict[str, Any] = {
        "orbit": args.orbit,
        "params": _params_json(params),
        "velocity": args.velocity,
        "gain": gain,
        "deadbeat_gain": params.deadbeat_gain,
        "gain_range": [lo, hi],
        "velocity_error_factor": factor,
        "target_pre_impact": target,
        "steps": [
            {
                "x": float(roll.x[k]),
                "v": float(roll.v[k]),
                "step_length": float(roll.step_length[k]),
                "stance": Stance(int(roll.stance[k])).name.lower(),
            }
            for k in range(roll.x.size)
        ],
    }
    if args.orbit == "p2":
        payload["x_minus_left"] = args.x_minus
        payload["d2"] = ctrl.orbit.d2  # type: ignore[union-attr]
    _check_finite(payload, f"{args.orbit.upper()} stabilization")

    def text() -> str:
        lines = [
            f"{args.orbit.upper()} stabilization, velocity {args.velocity:+.6g} m/s, gain K = {gain:.6g} s "
            f"(deadbeat K* = {params.deadbeat_gain:.6g} s, stable for {lo:g} < K < {hi:.6g} s)",
            f"  velocity error factor per step: {factor:+.6f}",
            f"  {'step':>5} {'stance':>6} {'x- [m]':>12} {'v- [m/s]':>12} {'l [m]':>12}",
        ]
        for k, s in enumerate(payload["steps"]):
            lines.append(
                f"  {k:5d} {s['stance']:>6} {s['x']:+12.6f} {s['v']:+12.6f} {s['step_length']:+12.6f}"
            )
        return "\n".join(lines)

    emit(payload, args.json, text)
    return 0


def register(sub: Any) -> None:
    """Add ``orbit`` and ``stabilize`` to the ``hlip`` subparsers ``sub``."""
    parent = _params_parent()
    velocity_help = "average (net) walking velocity v_d [m/s] (default 0)"

    orbit = sub.add_parser(
        "orbit",
        help="P1 / P2 orbits of the H-LIP (seed Theorems 1.1, 1.2)",
        description="Boundary states and step lengths of a P1 or P2 H-LIP orbit (seed Sec. II-B).",
    )
    osub = orbit.add_subparsers(dest="orbit", metavar="ORBIT", required=True)
    op1 = osub.add_parser(
        "p1",
        parents=[parent],
        help="the unique P1 orbit of a velocity",
        description="The unique Period-1 orbit of average velocity V (seed Theorem 1.1, Eq. 9).",
    )
    op1.add_argument("--velocity", type=_number, default=0.0, help=velocity_help)
    op1.set_defaults(func=_cmd_orbit)
    op2 = osub.add_parser(
        "p2",
        parents=[parent],
        help="a P2 orbit of a velocity",
        description="A Period-2 orbit of average velocity V (seed Theorem 1.2, Prop. 1.4 with sech^2 in "
        "Eq. 12), chosen by its left-stance pre-impact position or by its step asymmetry (half the "
        "step-length difference).",
    )
    op2.add_argument("--velocity", type=_number, default=0.0, help=velocity_help)
    which = op2.add_mutually_exclusive_group()
    which.add_argument(
        "--x-minus",
        type=_number,
        default=None,
        help="left-stance pre-impact position x^-_L [m] (default 0)",
    )
    which.add_argument(
        "--step-asymmetry",
        "--step-width",  # its old name (the Cassie JSON's step_width is a lateral foot placement)
        dest="step_width",
        type=_number,
        default=None,
        help="half step-length difference w = (l_R - l_L)/2 [m], instead of --x-minus",
    )
    op2.set_defaults(func=_cmd_orbit)

    stab = sub.add_parser(
        "stabilize",
        help="stepping stabilization of an orbit (seed Theorems 2.1, 2.2)",
        description="Iterate the step-to-step map under the seed's stepping law (Eq. 13 for P1, Eq. 19 "
        "for P2) from a pre-impact state; prints the pre-impact state and step length of every step.",
    )
    ssub = stab.add_subparsers(dest="orbit", metavar="ORBIT", required=True)
    for kind in ("p1", "p2"):
        sp = ssub.add_parser(
            kind,
            parents=[parent],
            help=f"stabilize a {kind.upper()} orbit",
            description=f"Stabilize a {kind.upper()} orbit from the pre-impact state (--x0, --v0)"
            + (" of the left stance." if kind == "p2" else "."),
        )
        sp.add_argument("--velocity", type=_number, default=0.0, help=velocity_help)
        if kind == "p2":
            sp.add_argument(
                "--x-minus",
                type=_number,
                default=0.0,
                help="left-stance pre-impact position x^-_L of the target orbit [m] (default 0)",
            )
        sp.add_argument("--x0", type=_number, required=True, help="initial pre-impact position [m]")
        sp.add_argument("--v0", type=_number, required=True, help="initial pre-impact velocity [m/s]")
        sp.add_argument(
            "--gain",
            type=gain_arg,
            default="deadbeat",
            help="scalar gain K [s] or 'deadbeat' (K* = csch(lam T_SSP)/lam, Eq. 15; default deadbeat)",
        )
        sp.add_argument(
            "--steps", type=steps_arg, default=10, help=f"number of steps, 0..{MAX_STEPS} (default 10)"
        )
        sp.set_defaults(func=_cmd_stabilize)
