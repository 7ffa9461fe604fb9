"""Scoring an estimator against the simulator (ground truth used only here, never by the estimator).

:class:`EstimationMonitor` records, after each physics step, the pelvis velocity error (estimate
minus ``qvel[0:3]``, world frame) [m/s], the yaw of ``R_hat R^T`` [rad], the position error
``|p_hat - p|`` [m], MuJoCo's foot contacts (a foot geom touching a non-robot geom) and the
detector's contact state. :func:`match_touchdowns` pairs the true steps (a foot's first contact
after at least ``min_air_s`` without one, after ``t_min``) with the detector's touchdowns within
``+-window_s``; unpaired detections count as false. Used by ``hlip cassie walk --estimator inekf``
(``run_walk``) and the evaluation harness (:mod:`hlip.experiments.estimation`).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.robots.cassie import spec as cst
from hlip.robots.observation import Observation
from hlip.sim.estimators.cassie_inekf import CassieEstimator
from hlip.sim.rows import RowCopier, monitor_row, monitor_table, resident_zeros

__all__ = ["EstimationMonitor", "match_touchdowns"]

FloatArray = NDArray[np.float64]


class EstimationMonitor:
    """Per-tick errors of a :class:`CassieEstimator` on a run of ``n`` ticks at most.

    Args:
        model, data: The simulation (read only).
        n: Most ticks recorded.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, n: int) -> None:
        self.model, self.data = model, data
        self._feet = [cst.foot_collision_geom(model, s) for s in cst.SIDES]
        # the world body's geoms: floor, terrain
        self._world_mask = np.asarray(model.geom_bodyid) == 0
        self._feet_ids = np.array(self._feet, dtype=np.int64)
        self._no_contacts = np.zeros((0, 2), np.int32)
        # the arrays written per tick are resident (hlip.sim.rows.resident_zeros: no page faults in
        # the loop); yaw and perr are written once, by summary()
        self.verr = resident_zeros((n, 3))
        self.yaw = np.zeros(n)
        self.perr = np.zeros(n)
        self.truth_contact = resident_zeros((n, 2), bool)
        self.detected_contact = resident_zeros((n, 2), bool)
        self.t = resident_zeros(n)
        self.k = 0
        # per tick, the raw values behind yaw and perr (both computed in one pass by summary())
        self._quat = resident_zeros((n, 4))
        self._R_hat = resident_zeros((n, 3, 3))
        self._p_imu_hat = resident_zeros((n, 3))
        self._p = resident_zeros((n, 3))
        self._r_imu = np.zeros(3)
        self._qvel0 = data.qvel[0:3]  # views, taken once (data is the run's, never replaced)
        self._rows: RowCopier | None = None
        self._table = monitor_table(
            self._qvel0, self.verr, self._feet_ids, self._world_mask, self.truth_contact
        )
        self._bound: tuple[Any, ...] = ()

    def _bind(self, est: CassieEstimator) -> None:
        """The per-tick copies as one :class:`~hlip.sim.rows.RowCopier` on ``est``'s arrays (made
        again should the filter or the detector replace one of them)."""
        f, d = est.filter, self.data
        self._bound = (f.R, f.p, est.contact.contact)
        self._rows = RowCopier(
            [
                (d.qpos[3:7], self._quat),
                (f.R, self._R_hat),
                (f.p, self._p_imu_hat),
                (d.qpos[0:3], self._p),
                (est.contact.contact, self.detected_contact),
            ]
        )

    def record(self, est: CassieEstimator, obs: Observation) -> None:
        """One tick: ``obs`` is the estimator's observation after the step. Only copies (the loop's
        cost): the yaw and the position error are computed from them in :meth:`summary`."""
        i, d = self.k, self.data
        if i >= self.t.size:
            return
        f = est.filter
        b = self._bound
        if not b or f.R is not b[0] or f.p is not b[1] or est.contact.contact is not b[2]:
            self._bind(est)
        assert self._rows is not None
        self.t[i] = d.time
        if i == 0:
            self._r_imu[:] = est.r_imu  # the IMU's place in the pelvis: the estimator's constant
        # pelvis quaternion and position, the filter's R and p, detected contacts; the velocity
        # error; the feet's contacts with the world body's geoms (floor, terrain) in the list
        geom = d.contact.geom if d.ncon else self._no_contacts
        monitor_row(self._rows.table, self._table, i, obs.v_pelvis_in_world_m_s, geom)
        self.k = i + 1

    def _finish(self) -> None:
        """``yaw`` [rad] (of ``R_hat R^T``; NaN where its rotation vector's z exceeds pi) and ``perr``
        [m] of the ticks recorded, from the raw per-tick values."""
        k = self.k
        R = np.zeros((k, 9))
        for j in range(k):  # MuJoCo's own conversion, as the simulator has it
            mujoco.mju_quat2Mat(R[j], self._quat[j])
        dR = np.einsum("kij,klj->kil", self._R_hat[:k], R.reshape(k, 3, 3))
        c = np.clip(0.5 * (np.trace(dR, axis1=1, axis2=2) - 1.0), -1.0, 1.0)
        t = np.arccos(c)
        wz = dR[:, 1, 0] - dR[:, 0, 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.where(t < 1e-6, 0.5 * wz, t / (2.0 * np.sin(t)) * wz)
        self.yaw[:k] = np.where(np.abs(z) < np.pi, np.arctan2(dR[:, 1, 0], dR[:, 0, 0]), np.nan)
        # the estimated pelvis origin, p_imu - R_hat r_imu (CassieEstimator.pelvis_position_m)
        p_hat = self._p_imu_hat[:k] - self._R_hat[:k] @ self._r_imu
        self.perr[:k] = np.linalg.norm(p_hat - self._p[:k], axis=1)

    def summary(self, t_min_s: float, min_air_s: float = 0.1, window_s: float = 0.02) -> dict[str, Any]:
        """Figures of the ticks recorded: velocity rms error (norm and per axis) [m/s], final and
        largest |yaw drift| [rad], final and largest position drift [m], ``touchdown``
        (:func:`match_touchdowns` of the steps after ``t_min_s``)."""
        self._finish()
        k = self.k
        verr, yaw, perr = self.verr[:k], self.yaw[:k], self.perr[:k]
        touch = match_touchdowns(
            self.t[:k], self.truth_contact[:k], self.detected_contact[:k], min_air_s, window_s, t_min_s
        )
        nan = float("nan")
        return {
            "velocity_rms_error_m_s": float(np.sqrt(np.mean(np.sum(verr**2, axis=1)))) if k else nan,
            "velocity_rms_error_xyz_m_s": [float(x) for x in np.sqrt(np.mean(verr**2, axis=0))] if k else [],
            "yaw_drift_rad": float(yaw[-1]) if k else nan,
            "yaw_drift_max_rad": float(np.nanmax(np.abs(yaw))) if k else nan,
            "position_drift_m": float(perr[-1]) if k else nan,
            "position_drift_max_m": float(perr.max()) if k else nan,
            "touchdown": touch,
        }


def _stances(tc: NDArray[np.bool_], gap: int) -> list[tuple[int, int]]:
    """Contact runs of one foot merged across gaps of fewer than ``gap`` samples: (first, last) sample
    of each stance (bounces and chatter on an edge stay inside one)."""
    idx = np.flatnonzero(tc)
    if idx.size == 0:
        return []
    cut = np.flatnonzero(np.diff(idx) > gap)
    starts = np.concatenate(([idx[0]], idx[cut + 1]))
    ends = np.concatenate((idx[cut], [idx[-1]]))
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True)]


def match_touchdowns(
    t: FloatArray,
    truth: NDArray[np.bool_],
    det: NDArray[np.bool_],
    min_air_s: float,
    window_s: float,
    t_min: float,
) -> dict[str, Any]:
    """Pair the true steps with detected touchdowns (see the module docstring); delays in [ms].

    Also, per foot, the true stances (MuJoCo contacts merged across gaps shorter than ``min_air_s``,
    so a step starts each stance after the first): ``false_in_swing`` counts detected touchdowns
    after ``t_min`` outside every stance (from ``window_s`` before its first contact to its last),
    ``liftoffs_in_stance`` the detected lift-offs inside a stance followed by a touchdown before it
    ends (the detector let go of a foot the simulator still had down, bounces included), and
    ``late`` lists the steps not detected within 5 ms: leg, time [s], delay [ms] (None: missed) and
    the duration of the step's first contact [ms] (a glancing touch before the landing is short)."""
    delays: list[float] = []
    missed: list[dict[str, float]] = []
    late: list[dict[str, float | None]] = []
    n_false = 0
    n_steps = 0
    n_false_swing = 0
    n_lift_stance = 0
    dt = float(t[1] - t[0]) if t.size > 1 else 5e-4
    gap = round(min_air_s / dt)
    win = round(window_s / dt)
    for leg in range(2):
        tc, dc = truth[:, leg], det[:, leg]
        air = 0.0
        steps = []
        for i in range(1, t.size):
            if tc[i] and not tc[i - 1] and air >= min_air_s and t[i] > t_min:
                steps.append(i)
            air = 0.0 if tc[i] else air + dt
        rise_i = [i for i in range(1, t.size) if dc[i] and not dc[i - 1]]
        fall_i = [i for i in range(1, t.size) if dc[i - 1] and not dc[i]]
        rises = [float(t[i]) for i in rise_i]
        used: set[int] = set()
        for i_s in steps:
            ts = float(t[i_s])
            n_steps += 1
            first = i_s
            while first + 1 < t.size and tc[first + 1]:
                first += 1
            contact_ms = (first - i_s + 1) * dt * 1e3
            cand = [j for j, tr in enumerate(rises) if abs(tr - ts) <= window_s and j not in used]
            if cand:
                used.add(cand[0])
                delays.append(rises[cand[0]] - ts)
                if abs(delays[-1]) > 5e-3 + 1e-9:
                    late.append(
                        {"leg": leg, "t": ts, "delay_ms": delays[-1] * 1e3, "first_contact_ms": contact_ms}
                    )
            else:
                missed.append({"leg": float(leg), "t": ts})
                late.append({"leg": leg, "t": ts, "delay_ms": None, "first_contact_ms": contact_ms})
        n_false += len(rises) - len(used)
        stances = _stances(tc, gap)
        n_false_swing += sum(
            1 for r in rise_i if t[r] > t_min and not any(a - win <= r <= b for a, b in stances)
        )
        for a, b in stances:
            n_lift_stance += sum(
                1 for f in fall_i if t[f] > t_min and a < f <= b and any(f < r <= b for r in rise_i)
            )
    ms = np.array(delays) * 1e3
    nan = float("nan")
    return {
        "steps": n_steps,
        "detected": len(delays),
        "missed": missed,
        "false_touchdowns": n_false,
        "false_in_swing": n_false_swing,
        "liftoffs_in_stance": n_lift_stance,
        "mean_delay_ms": float(ms.mean()) if ms.size else nan,
        "max_delay_ms": float(ms.max()) if ms.size else nan,
        "min_delay_ms": float(ms.min()) if ms.size else nan,
        "within_5ms": int(np.sum(np.abs(ms) <= 5.0 + 1e-6)),  # |delay| <= 5 ms (ticks of 0.5 ms)
        "delays_ms": [round(float(x), 2) for x in ms],
        "late": late,
    }
