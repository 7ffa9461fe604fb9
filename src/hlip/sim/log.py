"""The record of a walking run: :class:`WalkLog` (arrays per tick, one event per step, the config
tree it ran with), its save / load, and :class:`WalkRecorder`, which fills it from the loop."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.config import config_hash, from_dict, to_dict
from hlip.domain import Domain
from hlip.planner.compensation_kernel import numpy_blas_routine
from hlip.robots.cassie.controller import TickInfo
from hlip.robots.observation import Command, Observation
from hlip.sim.backend import MujocoBackend
from hlip.sim.rows import RowCopier, log_row, log_table, resident_zeros
from hlip.sim.walk_config import FALL_HEIGHT_M, WalkConfig

__all__ = ["SATURATION_RATIO", "WalkLog", "WalkRecorder"]

FloatArray = NDArray[np.float64]

_ARRAYS = (
    "t",
    "qpos",
    "qvel",
    "torques",
    "domain",
    "stance",
    "com_position",
    "com_velocity",
    "pelvis_height",
    "controller_s",
    "qp_ok",
    "qp_delta",
    "clf_value",
    "clf_active",
)
SATURATION_RATIO = 0.99  # |tau| / limit at or above which a torque counts as saturated


@dataclass
class WalkLog:
    """Record of one run (one row per logged tick).

    Arrays: ``t`` [s], ``qpos``, ``qvel`` (MuJoCo state), ``torques`` [N m] (joint side, actuator
    order), ``domain`` (:class:`hlip.domain.Domain` values: 0 SSP, 1 DSP, 2 stand), ``stance``
    (:class:`hlip.orbits.Stance` values in SSP: 0 left, 1 right; -1 outside SSP),
    ``com_position`` [m], ``com_velocity`` [m/s] (ground truth), ``pelvis_height`` [m],
    ``controller_s`` (controller tick wall time [s]), ``qp_ok`` (QP solved), ``qp_delta`` (CLF slack),
    ``clf_value`` (the CLF V of the tick's QP), ``clf_active`` (its CLF decrease row active).
    ``steps``: one dict per support switch (t, stance
    ("left" / "right", the stance leg of the SSP that ended), step_length, step_width
    (foot centres at the end of DSP), t_ssp, t_dsp, desired_step_length, desired_step_width (commanded
    at touchdown), correction_x, correction_y (model-error compensation), x_pre, vx_pre, y_pre, vy_pre
    (the measured pre-impact H-LIP state of the SSP that ended), step_length_td, step_width_td (the
    realised step at touchdown, in the planner's pivots), tracked_step_length, tracked_step_width (the
    step target the QP tracked on the last SSP tick)). ``wall_s``: wall time of the run [s].
    """

    config: WalkConfig
    t: FloatArray
    qpos: FloatArray
    qvel: FloatArray
    torques: FloatArray
    domain: NDArray[np.int8]
    stance: NDArray[np.int8]
    com_position: FloatArray
    com_velocity: FloatArray
    pelvis_height: FloatArray
    controller_s: FloatArray
    qp_ok: NDArray[np.bool_]
    qp_delta: FloatArray
    clf_value: FloatArray
    clf_active: NDArray[np.bool_]
    steps: list[dict[str, Any]]
    torque_limits: FloatArray
    wall_s: float
    qp_failures: list[dict[str, Any]] = field(default_factory=list)
    fall_time_s: float | None = None  # first simulated time with the pelvis below FALL_HEIGHT_M [s]
    # estimator scores against the simulator (EstimationMonitor.summary; None with estimator "truth")
    estimation: dict[str, Any] | None = None

    def fell(self) -> bool:
        """Whether the pelvis went below :data:`FALL_HEIGHT_M` at any tick (logged or not) or the run
        ended early."""
        short = self.t.size == 0 or self.t[-1] < self.config.duration - 0.01
        return bool(self.fall_time_s is not None or short or np.any(self.pelvis_height < FALL_HEIGHT_M))

    def final_velocity(self, window_s: float = 2.0) -> tuple[float, float]:
        """Mean COM velocity (vx, vy) [m/s] over the last ``window_s``, trimmed to whole strides.

        A P2 gait oscillates with a period of two steps (the lateral velocity swings by ~0.5 m/s), so
        a window that is not a whole number of strides is biased; the window is cut at support
        switches to an even number of steps and the mean is the COM displacement over it divided by
        its duration. Falls back to the plain mean when fewer than two steps lie in the window.
        """
        if self.t.size == 0:
            return (0.0, 0.0)
        t_end = float(self.t[-1])
        ev = [e["t"] for e in self.steps if e["t"] >= t_end - window_s]
        if len(ev) >= 3:
            n = (len(ev) - 1) // 2 * 2
            ta, tb = ev[0], ev[n]
            ia, ib = np.searchsorted(self.t, [ta, tb])
            ib = min(int(ib), self.t.size - 1)
            dt = float(self.t[ib] - self.t[ia])
            if dt > 0:
                dp = self.com_position[ib] - self.com_position[ia]
                return (float(dp[0] / dt), float(dp[1] / dt))
        last = self.t >= t_end - window_s
        v = self.com_velocity[last].mean(axis=0)
        return (float(v[0]), float(v[1]))

    def placement_error_rms(self, after_s: float | None = None) -> dict[str, float]:
        """Touchdown placement error (issue 9): realised step (new pivot minus old at touchdown)
        minus the step target the QP tracked at that moment, rms [m] over the steps from ``after_s``
        (default ``command_time + 2`` s) for step length and step width (0 when no step)."""
        t0 = self.config.command_time + 2.0 if after_s is None else after_s
        ev = [e for e in self.steps if e["t"] >= t0 and "step_length_td" in e]
        if not ev:
            return {"step_length": 0.0, "step_width": 0.0}

        def rms(real: str, tracked: str, desired: str) -> float:
            d = [e[real] - e.get(tracked, e[desired]) for e in ev]
            return float(np.sqrt(np.mean(np.square(d))))

        return {
            "step_length": rms("step_length_td", "tracked_step_length", "desired_step_length"),
            "step_width": rms("step_width_td", "tracked_step_width", "desired_step_width"),
        }

    def clf_active_fraction(self) -> float:
        """Share of the logged SSP ticks with the CLF decrease row active."""
        ssp = self.domain == int(Domain.SSP)
        return float(np.mean(self.clf_active[ssp])) if np.any(ssp) else 0.0

    def saturation_fraction(self) -> float:
        """Share of the logged ticks with some torque at or above :data:`SATURATION_RATIO` of its
        limit."""
        if not self.torques.size:
            return 0.0
        return float(np.mean(np.max(np.abs(self.torques) / self.torque_limits, axis=1) >= SATURATION_RATIO))

    def summary(self) -> dict[str, Any]:
        """Headline numbers (JSON-serialisable)."""
        t = self.t
        v = self.final_velocity()
        sim_s = float(t[-1] - t[0]) if t.size > 1 else 0.0
        ctl_ms = self.controller_s * 1e3
        return {
            "config": to_dict(self.config),
            "config_hash": config_hash(self.config),
            "composition": self.config.name,
            "command": list(self.config.velocity),
            "fell": self.fell(),
            "duration_s": sim_s,
            "final_velocity": [v[0], v[1]],
            "steps": self.steps,
            "n_steps": len(self.steps),
            "max_torque_ratio": float(np.max(np.abs(self.torques) / self.torque_limits))
            if self.torques.size
            else 0.0,
            "controller_ms": {
                "median": float(np.median(ctl_ms)) if ctl_ms.size else 0.0,
                "p99": float(np.percentile(ctl_ms, 99)) if ctl_ms.size else 0.0,
            },
            "realtime_factor": sim_s / self.wall_s if self.wall_s > 0 else 0.0,
            "pelvis_height_min": float(self.pelvis_height.min()) if self.pelvis_height.size else 0.0,
            "qp_failures": int(np.sum(~self.qp_ok)),
            "placement_error_rms": self.placement_error_rms(),
            "clf_active_fraction": self.clf_active_fraction(),
            "saturation_fraction": self.saturation_fraction(),
            **self._estimation_summary(),
        }

    def _estimation_summary(self) -> dict[str, Any]:
        """``estimator`` and ``touchdown`` blocks when an estimator was scored (delays [ms] null
        when no touchdown was paired)."""
        e = self.estimation
        if e is None:
            return {}

        def num(x: float) -> float | None:
            return float(x) if np.isfinite(x) else None

        td = e["touchdown"]
        return {
            "estimator": {
                "kind": self.config.estimator.name,
                "sensors": self.config.estimator.sensors.mode,
                "velocity_rms_error_m_s": num(e["velocity_rms_error_m_s"]),
                "yaw_drift_rad": num(e["yaw_drift_rad"]),
                "position_drift_m": num(e["position_drift_m"]),
            },
            "touchdown": {
                "steps": int(td["steps"]),
                "detected": int(td["detected"]),
                "within_5ms": int(td["within_5ms"]),
                "false_touchdowns": int(td["false_touchdowns"]),
                "mean_delay_ms": num(td["mean_delay_ms"]),
                "max_delay_ms": num(td["max_delay_ms"]),
            },
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write ``PATH`` (.npz arrays) and ``PATH`` with suffix .json (config, steps, summary)."""
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_suffix(".npz")
        p.parent.mkdir(parents=True, exist_ok=True)
        arrays = {k: getattr(self, k) for k in _ARRAYS}
        np.savez_compressed(p, torque_limits=self.torque_limits, **arrays)
        meta = {
            "config": to_dict(self.config),
            "config_hash": config_hash(self.config),
            "steps": self.steps,
            "wall_s": self.wall_s,
            "qp_failures": self.qp_failures[:100],
            "fall_time_s": self.fall_time_s,
            "estimation": self.estimation,
            "summary": {k: v for k, v in self.summary().items() if k not in ("steps", "config")},
        }
        p.with_suffix(".json").write_text(json.dumps(meta, indent=2))
        return p

    @staticmethod
    def load(path: str | os.PathLike[str]) -> WalkLog:
        """Inverse of :meth:`save`."""
        p = Path(path)
        if p.suffix != ".npz":
            p = p.with_suffix(".npz")
        meta = json.loads(p.with_suffix(".json").read_text())
        with np.load(p) as z:
            arrays = {k: z[k] for k in _ARRAYS if k in z}
            arrays.setdefault("clf_active", np.zeros(arrays["t"].shape, bool))  # logs before issue 9
            limits = z["torque_limits"]
        return WalkLog(
            config=from_dict(WalkConfig, meta["config"]),
            steps=meta["steps"],
            torque_limits=limits,
            wall_s=float(meta["wall_s"]),
            qp_failures=meta.get("qp_failures", []),
            fall_time_s=meta.get("fall_time_s"),
            estimation=meta.get("estimation"),
            **arrays,
        )


class WalkRecorder:
    """Fills the arrays of a :class:`WalkLog` from the loop's ticks (one row every ``log_every``)."""

    def __init__(
        self, model: mujoco.MjModel, backend: MujocoBackend, n_ticks: int, log_every: int = 1
    ) -> None:
        n_log = (n_ticks + log_every - 1) // log_every
        nq, nv, nu = model.nq, model.nv, model.nu
        self.backend, self.log_every, self.k = backend, log_every, 0
        # every per-tick array resident from here (hlip.sim.rows.resident_zeros: no page faults in
        # the loop); the scalar columns as rows of three stacks (float, int8, bool): the compiled row
        # (hlip.sim.rows.log_row) writes them by one index; the log's arrays are these rows
        self._S = resident_zeros((4, n_log))  # t, controller_s, qp_delta, clf_value
        self._I = resident_zeros((2, n_log), np.int8)  # domain, stance
        self._B = resident_zeros((2, n_log), bool)  # qp_ok, clf_active
        self.rec: dict[str, Any] = {
            "t": self._S[0],
            "qpos": resident_zeros((n_log, nq)),
            "qvel": resident_zeros((n_log, nv)),
            "torques": resident_zeros((n_log, nu)),
            "domain": self._I[0],
            "stance": self._I[1],
            "com_position": resident_zeros((n_log, 3)),
            "com_velocity": resident_zeros((n_log, 3)),
            "pelvis_height": resident_zeros(n_log),
            "controller_s": self._S[1],
            "qp_ok": self._B[0],
            "qp_delta": self._S[2],
            "clf_value": self._S[3],
            "clf_active": self._B[1],
        }
        self.steps: list[dict[str, Any]] = []
        self.failures: list[dict[str, Any]] = []
        d = backend.data  # views, taken once (an attribute access builds a new view)
        self._model, self._data = model, d
        self._qvel = d.qvel
        self._jac_com = np.zeros((3, nv))
        r = self.rec
        self._ddot = numpy_blas_routine("ddot")  # 0: another numpy build (clf_active then from the QPResult)
        self._ints = np.zeros(2, np.int64)  # ddot's n and increment
        self._table = log_table(
            model, d, self._jac_com, r["com_velocity"], r["torques"], self._S, self._I, self._B, self._ints,
            self._ddot,
        )  # fmt: skip
        # the state's rows in one compiled copy (the same bytes as the numpy row assignments)
        self._rows = RowCopier(
            [
                (d.qpos, r["qpos"]),
                (d.qvel, r["qvel"]),
                (d.subtree_com[1], r["com_position"]),
                (d.qpos[2:3], r["pelvis_height"]),
            ]
        )
        self._n_rows = self._rows.rows
        self._copies = self._rows.table
        # a tick without a QP: its solution, C and u unused (empty, of the types of a QP's)
        self._no_z, self._no_c = np.zeros(0), np.zeros((0, 0))

    def tick(self, i: int, obs: Observation, cmd: Command, info: TickInfo) -> None:
        """Record tick ``i`` (after the controller, before the physics step): one compiled call
        (:func:`hlip.sim.rows.log_row`) writes the row, ``clf_active`` included (computed there as
        ``QPResult.clf_active`` computes it: the Python property's dot costs 5-12 us a tick in the
        loop, its code cold after the controller's)."""
        event = info.step_event
        if event is not None:
            self.steps.append(event)
        qp = info.qp
        if qp is not None:
            ok = qp.ok
            if not ok and len(self.failures) < 1000:
                self.failures.append({"t": obs.t_s, "status": qp.status})
        if i % self.log_every:
            return
        k = self.k
        if k >= self._n_rows:
            raise IndexError(f"WalkRecorder: row {k} outside [0, {self._n_rows})")
        stance = info.stance
        st = -1 if stance is None else int(stance)
        # qpos, qvel, COM position, pelvis height; the ground-truth COM velocity
        # (MujocoBackend.com_velocity_in_world_m_s: mj_jacSubtreeCom's J times qvel), the torques,
        # the scalar columns (a tick without a QP: delta 0, V 0, ok, CLF inactive)
        if qp is None:
            z = c = self._no_z
            log_row(
                self._copies, self._table, k, cmd.torques_nm, self._data.time, info.tick_s,
                int(info.domain), st, True, 0.0, 0.0, 0, z, self._no_c, c, 0,
            )  # fmt: skip
        else:
            p = qp.problem
            clf = -1 if self._ddot else int(qp.clf_active)  # -1: computed by log_row (numpy's ddot)
            if not log_row(
                self._copies, self._table, k, cmd.torques_nm, self._data.time, info.tick_s,
                int(info.domain), st, ok, qp.delta, p.V, clf, qp.z, p.C, p.u, p.clf_row,
            ):  # fmt: skip
                self._B[1, k] = qp.clf_active  # (not computable there: the property)
        self.k = k + 1

    def log(
        self,
        config: WalkConfig,
        torque_limits: FloatArray,
        wall_s: float,
        fall_time_s: float | None,
        estimation: dict[str, Any] | None = None,
    ) -> WalkLog:
        """The :class:`WalkLog` of the rows recorded so far."""
        arrays = {key: val[: self.k] for key, val in self.rec.items()}
        return WalkLog(
            config=config,
            steps=self.steps,
            torque_limits=torque_limits,
            wall_s=wall_s,
            qp_failures=self.failures,
            fall_time_s=fall_time_s,
            estimation=estimation,
            **arrays,
        )
