"""``hlip cassie ...``: walking runs of the Cassie model (``walk``), ``push`` and the viewer (``view``).

``hlip cassie walk --sagittal p1|p2 --coronal p1|p2 --velocity VX VY [--duration S]
[--command-time T] [--model-error off|w|w+step] [--qp tracking|clf] [--json] [--log FILE]
[--model PATH] [--solver active-set|proxqp|osqp|daqp] [--estimator truth|inekf]
[--sensors ideal|noisy] [--config FILE]
[--set KEY=VALUE ...] [--print-config]`` simulates stand -> step in place -> walk and prints the
summary (``--json``: one JSON document on stdout, with the resolved config tree under ``"config"``).
A progress line goes to stderr every simulated second (sim time, realtime factor). The flags are
shortcuts of config tree keys (:mod:`hlip.apps.cassie_args`).
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import Any

from hlip.apps import viewer
from hlip.apps.cassie_args import (
    add_estimator_arguments,
    add_model_argument,
    add_orbit_arguments,
    add_solver_argument,
    resolve_walk_config,
)
from hlip.apps.cassie_outputs import (
    add_walk_output_arguments,
    check_walk_outputs,
    save_log,
    window_warnings,
    write_walk_outputs,
)
from hlip.apps.cassie_push_cli import register_push
from hlip.apps.cli_common import MAX_SIM_TIME_S, ArgumentParser, bounded_float, emit
from hlip.cli_config import add_config_arguments, print_config_if_asked
from hlip.sim.walk import run_walk

__all__ = ["MEASURED_ENVELOPE_M_S", "add_walk_arguments", "cmd_walk", "inside_measured_envelope", "register"]

# The commands the envelope study measured (studies/envelope.toml, docs/cassie.md *Envelope*), as the
# convex polygon (vx, vy) [m/s] of its grid: forward -0.6 ... +1.0, lateral +-0.3, diagonals
# |vx| <= 0.6 with |vy| <= 0.2. A command outside it is allowed (up to 1 m/s per axis) but unmeasured.
MEASURED_ENVELOPE_M_S: tuple[tuple[float, float], ...] = (
    (1.0, 0.0), (0.6, 0.2), (0.0, 0.3), (-0.6, 0.2), (-0.6, -0.2), (0.0, -0.3), (0.6, -0.2),
)  # fmt: skip


def inside_measured_envelope(vx: float, vy: float, tol: float = 1e-9) -> bool:
    """Whether the command (vx, vy) [m/s] lies in :data:`MEASURED_ENVELOPE_M_S` (counter-clockwise,
    convex: inside = left of every edge)."""
    poly = MEASURED_ENVELOPE_M_S
    for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1], strict=True):
        if (x1 - x0) * (vy - y0) - (y1 - y0) * (vx - x0) < -tol:
            return False
    return True


def add_walk_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``hlip cassie walk``."""
    add_orbit_arguments(parser, velocity_help="commanded velocity [m/s], |v| <= 1 per axis (default 0 0)")
    parser.add_argument(
        "--duration",
        type=bounded_float(0.0, MAX_SIM_TIME_S, "s", open_lo=True),
        default=None,
        help=f"simulated time [s], at most {MAX_SIM_TIME_S:g} (10)",
    )
    parser.add_argument(
        "--command-time",
        type=bounded_float(0.0, MAX_SIM_TIME_S, "s"),
        default=None,
        help="when the command starts [s] (3.5; later than --duration: stepping in place only)",
    )
    parser.add_argument(
        "--gait",
        choices=("aslip", "simple"),
        default=None,
        help="stance/DSP leg lengths: the aSLIP optimized gait's (aslip, default) or nominal (simple)",
    )
    parser.add_argument(
        "--gait-timing",
        choices=("cassie", "aslip"),
        default=None,
        help="H-LIP T_SSP/T_DSP: Cassie's 0.35/0.05 s (default) or the aSLIP gait's (with --gait aslip)",
    )
    parser.add_argument(
        "--aslip-leg",
        choices=("physical", "actuated"),
        default=None,
        help="with --gait aslip: map the aSLIP's physical leg r = L - s (default) or its actuated length L",
    )
    parser.add_argument(
        "--model-error",
        choices=("off", "w", "w+step"),
        default=None,
        help="step-to-step model-error compensation (planner.gait.model_error): off, w (dynamics "
        "residual) or w+step (and the placement error; default)",
    )
    parser.add_argument(
        "--qp",
        choices=("tracking", "clf"),
        default=None,
        help="whole-body QP (wbc.weights.formulation): tracking (cost tracks the CLF's LQR law; "
        "default) or clf (the seed's CLF-QP: the CLF decrease row drives the outputs)",
    )
    parser.add_argument("--json", action="store_true", help="print the summary as JSON on stdout")
    parser.add_argument("--log", default=None, metavar="FILE", help="save the WalkLog (FILE.npz + FILE.json)")
    add_model_argument(parser)
    add_config_arguments(parser)
    add_solver_argument(parser)
    add_estimator_arguments(parser)


def _text(summary: dict[str, Any]) -> str:
    v = summary["final_velocity"]
    c = summary["command"]
    lines = [
        f"{summary['composition']}: command ({c[0]:+.3f}, {c[1]:+.3f}) m/s, "
        f"final velocity ({v[0]:+.3f}, {v[1]:+.3f}) m/s, fell: {summary['fell']}",
        f"steps: {summary['n_steps']}, max torque ratio {summary['max_torque_ratio']:.2f}, "
        f"min pelvis height {summary['pelvis_height_min']:.3f} m, QP failures {summary['qp_failures']}",
        f"controller tick median {summary['controller_ms']['median']:.3f} ms, "
        f"p99 {summary['controller_ms']['p99']:.3f} ms, realtime factor {summary['realtime_factor']:.2f}",
        f"placement error rms (length, width) ({summary['placement_error_rms']['step_length']:.4f}, "
        f"{summary['placement_error_rms']['step_width']:.4f}) m, CLF row active on "
        f"{100 * summary['clf_active_fraction']:.1f} % of SSP ticks, torques saturated on "
        f"{100 * summary['saturation_fraction']:.2f} % of ticks",
    ]
    if "estimator" in summary:
        e, td = summary["estimator"], summary["touchdown"]
        lines.append(
            f"estimator {e['kind']} ({e['sensors']} sensors): velocity rms error "
            f"{_num(e['velocity_rms_error_m_s'], 4)} m/s, yaw drift {_num(e['yaw_drift_rad'], 5)} rad, "
            f"position drift {_num(e['position_drift_m'], 3)} m; touchdowns detected "
            f"{td['detected']}/{td['steps']}, delay mean {_num(td['mean_delay_ms'], 1)} ms, "
            f"max {_num(td['max_delay_ms'], 1)} ms"
        )
    return "\n".join(lines)


def _num(x: float | None, digits: int) -> str:
    return "n/a" if x is None else f"{x:.{digits}f}"


def cmd_walk(args: argparse.Namespace) -> int:
    """Handler of ``hlip cassie walk``."""
    if args.velocity is not None:
        vx, vy = args.velocity
        if not (abs(vx) <= 1.0 and abs(vy) <= 1.0):
            sys.stderr.write(f"hlip: error: invalid --velocity = ({vx}, {vy}): each must be in [-1, 1] m/s\n")
            return 2
        if not inside_measured_envelope(vx, vy):
            sys.stderr.write(
                f"hlip: warning: --velocity ({vx}, {vy}) is outside the measured envelope (forward -0.6 ... "
                "+1.0 m/s, lateral +-0.3 m/s, diagonals |vx| <= 0.6 with |vy| <= 0.2; docs/cassie.md)\n"
            )
    if args.gait_timing == "aslip" and args.gait not in (None, "aslip"):
        sys.stderr.write("hlip: error: --gait-timing aslip needs --gait aslip\n")
        return 2
    config = resolve_walk_config(args)
    if print_config_if_asked(config, args):
        return 0

    def progress(t: float, rtf: float) -> None:
        sys.stderr.write(f"hlip cassie walk: t = {t:.1f} s, realtime factor {rtf:.2f}\n")
        sys.stderr.flush()

    def notice(message: str) -> None:
        sys.stderr.write(f"hlip cassie walk: {message}\n")
        sys.stderr.flush()

    check_walk_outputs(args)  # every output path is writable, before the run
    warnings = window_warnings(config)
    for w in warnings:
        sys.stderr.write(f"hlip: warning: {w}\n")
    log = run_walk(config, progress=progress, notice=notice)
    if args.log:
        path = save_log(log, args.log)
        sys.stderr.write(f"hlip cassie walk: log written to {path} (+ {path.with_suffix('.json').name})\n")
    summary = log.summary()
    payload = dict(summary)
    payload["warnings"] = list(warnings)
    payload["final_velocity"] = [float(x) if math.isfinite(x) else 0.0 for x in payload["final_velocity"]]
    emit(payload, args.json, lambda: _text(summary))
    write_walk_outputs(log, args)  # --plot / --video, rendered from the log
    return 0


def register(sub: Any) -> None:
    """Add ``cassie`` (``walk``, ``push`` and ``view``)."""
    cassie = sub.add_parser("cassie", help="Cassie in MuJoCo: CLF-QP walking with H-LIP stepping")
    csub = cassie.add_subparsers(dest="cassie_command", metavar="COMMAND", parser_class=ArgumentParser)
    csub.required = True
    walk = csub.add_parser(
        "walk",
        help="stand, step in place, then walk at a commanded velocity",
        description="Simulate Cassie (MuJoCo, compliant model as shipped) under the CLF-QP with H-LIP "
        "stepping: stand until 1 s, step in place, command (VX, VY) at --command-time. Settings: the "
        "config tree (--config, --set, --print-config; the flags are shortcuts of its keys).",
    )
    add_walk_arguments(walk)
    walk.set_defaults(func=cmd_walk)
    add_walk_output_arguments(walk)
    register_push(csub)
    view = csub.add_parser(
        "view",
        help="the walking controller in MuJoCo's interactive viewer (needs a display)",
        description="Interactive viewer: arrow keys change the commanded velocity, [ and ] the orbits.",
    )
    viewer.add_view_arguments(view)
    view.set_defaults(func=viewer.cli_view)
