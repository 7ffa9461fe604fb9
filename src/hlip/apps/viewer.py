"""``hlip cassie view``: the walking controller in MuJoCo's interactive viewer.

The simulation and the controller step in the calling thread (``mujoco.viewer.launch_passive``); the
viewer window shows the state after every rendered frame, and the loop sleeps so that simulated time
never runs ahead of wall time (on a slow CPU it runs slower than real time: the controller costs
about 1 ms per 0.5 ms tick). The commanded velocity and the orbit kinds change from the keyboard:

* Up / Down: vx +- 0.05 m/s; Left / Right: vy +- 0.05 m/s (left is +y); Space: stop (0, 0);
* ``[``: switch the sagittal orbit P1 <-> P2; ``]``: switch the coronal orbit P1 <-> P2;
* Backspace: reset the robot (it also resets by itself 1 s after a fall).

Changes apply at once to the H-LIP step planner (the stepping law is continuous in the SSP, so the
step target moves smoothly); a kind switch mid-step can make the robot stumble.

Without a display (neither ``DISPLAY`` nor ``WAYLAND_DISPLAY`` set) the command exits with code 2 and
one line pointing to ``hlip cassie walk --video``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import threading
import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, TextIO

from hlip.apps.cassie_args import (
    add_estimator_arguments,
    add_model_argument,
    add_orbit_arguments,
    add_solver_argument,
    resolve_walk_config,
)
from hlip.apps.cli_common import positive_float
from hlip.cli_config import add_config_arguments, print_config_if_asked
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import make_estimator
from hlip.sim.loop import run_loop, warm_up
from hlip.sim.walk import FALL_HEIGHT_M, WalkConfig, controller_config

__all__ = [
    "KEYS",
    "NO_DISPLAY_MESSAGE",
    "VELOCITY_LIMIT_M_S",
    "VELOCITY_STEP_M_S",
    "CommandState",
    "add_view_arguments",
    "cli_view",
    "has_display",
    "view",
]

VELOCITY_STEP_M_S = 0.05
VELOCITY_LIMIT_M_S = 0.6
# GLFW key codes (the viewer's key_callback receives them)
KEYS: Mapping[str, int] = {
    "up": 265,
    "down": 264,
    "left": 263,
    "right": 262,
    "space": 32,
    "sagittal": 91,  # [
    "coronal": 93,  # ]
    "reset": 259,  # Backspace
}
NO_DISPLAY_MESSAGE = (
    "hlip: error: no display (DISPLAY and WAYLAND_DISPLAY are unset), the interactive viewer needs one; "
    "render a video instead: hlip cassie walk ... --video out.mp4"
)
FRAME_S = 1.0 / 60.0  # simulated time between viewer syncs [s]


def has_display(env: Mapping[str, str] | None = None) -> bool:
    """Whether an X11 or Wayland display is available (``DISPLAY`` or ``WAYLAND_DISPLAY`` set)."""
    e = os.environ if env is None else env
    return bool(e.get("DISPLAY") or e.get("WAYLAND_DISPLAY"))


def _other(kind: str) -> str:
    return "p2" if kind == "p1" else "p1"


@dataclass
class CommandState:
    """What the keyboard asks for; written by the viewer thread, read by the simulation loop."""

    velocity: tuple[float, float] = (0.0, 0.0)
    sagittal: str = "p2"
    coronal: str = "p2"
    reset: bool = False
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    def on_key(self, keycode: int) -> str | None:
        """Apply one key press; returns a description of the change (None for other keys)."""
        with self.lock:
            vx, vy = self.velocity
            step = VELOCITY_STEP_M_S
            if keycode == KEYS["up"]:
                vx += step
            elif keycode == KEYS["down"]:
                vx -= step
            elif keycode == KEYS["left"]:
                vy += step
            elif keycode == KEYS["right"]:
                vy -= step
            elif keycode == KEYS["space"]:
                vx = vy = 0.0
            elif keycode == KEYS["sagittal"]:
                self.sagittal = _other(self.sagittal)
            elif keycode == KEYS["coronal"]:
                self.coronal = _other(self.coronal)
            elif keycode == KEYS["reset"]:
                self.reset = True
                return "reset"
            else:
                return None
            lim = VELOCITY_LIMIT_M_S
            # round to the 0.05 m/s grid (repeated += would drift)
            vx = round(max(-lim, min(lim, vx)) / step) * step
            vy = round(max(-lim, min(lim, vy)) / step) * step
            self.velocity = (vx + 0.0, vy + 0.0)
            return self.describe()

    def describe(self) -> str:
        vx, vy = self.velocity
        return f"s{self.sagittal.upper()}-c{self.coronal.upper()}, command ({vx:+.2f}, {vy:+.2f}) m/s"

    def snapshot(self) -> tuple[tuple[float, float], str, str, bool]:
        with self.lock:
            r = self.reset
            self.reset = False
            return self.velocity, self.sagittal, self.coronal, r


class _Session:
    """Backend + controller of one viewer run (recreated on reset)."""

    def __init__(self, model: Any, config: WalkConfig, backend: Any = None) -> None:
        warm_up(model)  # compile / load the controller's kernels before the paced loop
        # reusing the backend keeps its MjData, which the viewer renders
        self.backend = backend if backend is not None else MujocoBackend(model)
        # The command starts with the stepping (the keyboard drives it from then on).
        ctl_cfg = controller_config(config, command_time_s=min(config.command_time, config.stand_time))
        self.controller = CassieController(model, ctl_cfg)
        self.estimator = make_estimator(config.estimator, self.backend)
        self.obs = self.estimator.reset(self.backend.reset())

    def apply(self, velocity: tuple[float, float], sagittal: str, coronal: str) -> None:
        """Push the keyboard's command into the step planner (once the controller is commanded)."""
        if self.controller.commanded:
            self.controller.planner.set_command(sagittal, coronal, velocity)

    def ticks(self, n: int) -> None:
        """``n`` control ticks on the shared loop (:func:`hlip.sim.loop.run_loop`)."""
        _, self.obs = run_loop(self.backend, self.estimator, self.controller, n, first=self.obs)


def view(
    config: WalkConfig,
    *,
    duration_s: float | None = None,
    realtime: bool = True,
    stream: TextIO | None = None,
) -> int:
    """Run the controller in the interactive viewer until the window closes (or ``duration_s`` [s]
    of simulated time). Returns the exit code (2 without a display)."""
    out = sys.stderr if stream is None else stream
    if not has_display():
        out.write(NO_DISPLAY_MESSAGE + "\n")
        return 2
    import mujoco
    import mujoco.viewer

    model = load_model(config.robot.model)
    state = CommandState(velocity=config.velocity, sagittal=config.sagittal, coronal=config.coronal)
    session = _Session(model, config)

    def on_key(keycode: int) -> None:
        msg = state.on_key(keycode)
        if msg is not None:
            out.write(f"hlip cassie view: {msg}\n")
            out.flush()

    out.write(
        "hlip cassie view: arrows = vx/vy +-0.05 m/s, space = stop, [ / ] = sagittal / coronal P1<->P2, "
        f"backspace = reset; {state.describe()}\n"
    )
    out.flush()
    n_frame = max(1, round(FRAME_S / session.backend.dt_s))
    sim_total = 0.0
    fell_at: float | None = None
    before = set(threading.enumerate())
    with mujoco.viewer.launch_passive(model, session.backend.data, key_callback=on_key) as handle:
        wall0 = time.perf_counter()
        sim0 = session.backend.data.time
        while handle.is_running():
            velocity, sagittal, coronal, reset = state.snapshot()
            d = session.backend.data
            if reset or (fell_at is not None and d.time - fell_at > 1.0):
                cfg = replace(config, velocity=velocity, sagittal=sagittal, coronal=coronal)  # type: ignore[arg-type]
                with handle.lock():
                    session = _Session(model, cfg, backend=session.backend)
                fell_at = None
                wall0, sim0 = time.perf_counter(), d.time
            session.apply(velocity, sagittal, coronal)
            with handle.lock():
                session.ticks(n_frame)
            sim_total += n_frame * session.backend.dt_s
            if fell_at is None and d.qpos[2] < FALL_HEIGHT_M:
                fell_at = d.time
                out.write(f"hlip cassie view: fell at t = {d.time:.2f} s, resetting\n")
                out.flush()
            handle.sync()
            if realtime:
                ahead = (d.time - sim0) - (time.perf_counter() - wall0)
                if ahead > 0:
                    time.sleep(ahead)
            if duration_s is not None and sim_total >= duration_s:
                break
            if not math.isfinite(float(d.qpos[2])):
                fell_at = d.time
    # Let the viewer's render thread finish its GL teardown before the model is freed and the
    # interpreter exits (without this the process sometimes crashed at exit under Xvfb/Mesa).
    for th in set(threading.enumerate()) - before:
        th.join(timeout=2.0)
    out.write(f"hlip cassie view: closed after {sim_total:.2f} s simulated\n")
    return 0


def add_view_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``hlip cassie view``: the orbit / command shortcuts, ``--model``, the config tree
    options (``--config``, ``--set``, ``--print-config``, ``--solver``), ``--duration``, ``--no-realtime``."""
    add_orbit_arguments(
        parser, velocity_help="initial commanded velocity [m/s] (default 0 0); arrow keys change it"
    )
    add_model_argument(parser)
    add_config_arguments(parser)
    add_solver_argument(parser)
    add_estimator_arguments(parser)
    parser.add_argument(
        "--duration",
        type=positive_float,
        default=None,
        help="stop after this simulated time [s] (default: never)",
    )
    parser.add_argument(
        "--no-realtime", action="store_true", help="run as fast as possible (default: at most real time)"
    )


def cli_view(args: argparse.Namespace) -> int:
    """Handler of ``hlip cassie view``."""
    config = resolve_walk_config(args, WalkConfig(duration=1.0))
    if print_config_if_asked(config, args):
        return 0
    if not has_display():  # before loading the model
        sys.stderr.write(NO_DISPLAY_MESSAGE + "\n")
        return 2
    return view(config, duration_s=args.duration, realtime=not args.no_realtime)
