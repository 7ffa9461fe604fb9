"""Mirror symmetry of Cassie's walk (issue 9, item 4): the model's left/right asymmetries, and a
command against its mirror tick by tick.

``model``: every quantity of the Menagerie model whose right-side value is not the mirror image (y ->
-y, left <-> right) of the left one, with its size, at ``qpos0`` and at the ``home`` keyframe: body
masses, positions, COM positions and world inertias; joint anchors, axes, ranges, stiffness,
damping, armature, spring rest positions; actuator gears and ranges; the loop equalities' anchors;
geoms; sites.

``run``: run A = the command (vx, vy) and run B = its mirror (vx, -vy) (by default started on the
mirrored stance leg: the other leg than A's), record per tick the pelvis state, every hinge
joint and every body's world position, mirror run B (y -> -y, roll and yaw -> -, left <-> right
joints with the sign of each joint's mirrored axis) and report the divergence |A - mirror(B)|
over time: the first tick where it exceeds 1e-9, 1e-6, 1e-3 (and which quantity), and the final
velocities of both runs (``WalkLog.final_velocity``, last 2 s and 4 s).

``scripts/diagnostics/mirror.py`` is the command line; ``tests/test_cassie_mirror.py`` checks both.

    .venv/bin/python scripts/diagnostics/mirror.py model [--symmetric-model]
    .venv/bin/python scripts/diagnostics/mirror.py run p1 p1 0 0.3        # the defaults (B: right leg)
    .venv/bin/python scripts/diagnostics/mirror.py run p1 p1 0 0.3 --mirror-start --symmetric-model
    # the conventions fixed on the left leg (main before "command-side"): both runs start on the left
    .venv/bin/python scripts/diagnostics/mirror.py run p1 p1 0 0.3 --set first_stance=left --b-first left
    # B on the right leg but with the left leg's sagittal P2 phase (the sP2 convention's share)
    .venv/bin/python scripts/diagnostics/mirror.py run p2 p1 0 0.3 --symmetric-model --mirror-start \
        --b-set planner.gait.sagittal_p2_asymmetry_m=-0.05
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from hlip.config import set_dotted
from hlip.robots.cassie.command import first_stance_of
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model, torque_limits_nm
from hlip.robots.observation import Command, Observation
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import TruthEstimator
from hlip.sim.log import WalkLog, WalkRecorder
from hlip.sim.loop import LoopHooks, run_loop, warm_up
from hlip.sim.walk import WalkConfig, controller_config

__all__ = ["MirrorMap", "mirror_map", "model_asymmetries", "run_pair", "symmetrised_model"]

FloatArray = NDArray[np.float64]
MIRROR = np.diag([1.0, -1.0, 1.0])  # reflection y -> -y


def _other(name: str) -> str | None:
    if name.startswith("left-"):
        return "right-" + name[5:]
    if name.startswith("right-"):
        return "left-" + name[6:]
    return None


@dataclass(frozen=True)
class MirrorMap:
    """Index maps of the mirror: body ids, hinge joints (qpos, dof addresses and sign), actuators."""

    body: NDArray[np.int64]  # body b <-> body[b]
    hinge_names: tuple[str, ...]
    hinge_qadr: NDArray[np.int64]  # qpos address of each hinge
    hinge_mirror_qadr: NDArray[np.int64]  # ... of its mirror
    hinge_dadr: NDArray[np.int64]
    hinge_mirror_dadr: NDArray[np.int64]
    hinge_sign: FloatArray  # q_mirror = sign q
    actuator: NDArray[np.int64]  # actuator a <-> actuator[a]
    actuator_sign: FloatArray


def mirror_map(m: mujoco.MjModel) -> MirrorMap:
    """The mirror's index maps; a hinge's sign is -sign(a_R . M a_L) of the joint axes in the world
    at ``qpos0`` (a reflection turns a rotation about a by theta into one about M a by -theta)."""
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    body = np.array([m.body(_other(m.body(b).name) or m.body(b).name).id for b in range(m.nbody)])
    names, qa, qb, da, db, sg = [], [], [], [], [], []
    for j in range(m.njnt):
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
            continue
        k = m.joint(_other(m.joint(j).name) or m.joint(j).name).id
        names.append(m.joint(j).name)
        qa.append(m.jnt_qposadr[j])
        qb.append(m.jnt_qposadr[k])
        da.append(m.jnt_dofadr[j])
        db.append(m.jnt_dofadr[k])
        sg.append(-np.sign(float(d.xaxis[k] @ (MIRROR @ d.xaxis[j]))))
    sign = dict(zip(names, sg, strict=True))
    act, asg = [], []
    for a in range(m.nu):
        jn = m.joint(m.actuator_trnid[a, 0]).name
        act.append(m.actuator(_other(m.actuator(a).name) or m.actuator(a).name).id)
        asg.append(sign[jn])
    return MirrorMap(
        body,
        tuple(names),
        np.array(qa),
        np.array(qb),
        np.array(da),
        np.array(db),
        np.array(sg),
        np.array(act),
        np.array(asg),
    )


def _world_inertia(d: mujoco.MjData, m: mujoco.MjModel, b: int) -> FloatArray:
    R = d.ximat[b].reshape(3, 3)
    return R @ np.diag(m.body_inertia[b]) @ R.T


def model_asymmetries(m: mujoco.MjModel, tol: float = 1e-9) -> list[dict[str, Any]]:
    """Every left/right pair (and every centre element against its own mirror) whose values differ
    from the mirror image by more than ``tol``: ``{"what", "name", "size", "left", "right"}``."""
    mm = mirror_map(m)
    rows: list[dict[str, Any]] = []

    def check(what: str, name: str, a: Any, b: Any) -> None:
        a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
        size = float(np.max(np.abs(a - b))) if a.size else 0.0
        if size > tol:
            rows.append({"what": what, "name": name, "size": size, "left": a.tolist(), "right": b.tolist()})

    sign = dict(zip(mm.hinge_names, mm.hinge_sign, strict=True))
    for key in ("qpos0", "home"):
        d = mujoco.MjData(m)
        if key == "home":
            mujoco.mj_resetDataKeyframe(m, d, m.key(key).id)
        mujoco.mj_forward(m, d)
        for b in range(1, m.nbody):
            o = int(mm.body[b])
            if o < b:
                continue
            n = m.body(b).name
            check(f"{key}: body position", n, MIRROR @ d.xpos[b], d.xpos[o])
            check(f"{key}: body COM", n, MIRROR @ d.xipos[b], d.xipos[o])
            check(
                f"{key}: body world inertia",
                n,
                MIRROR @ _world_inertia(d, m, b) @ MIRROR,
                _world_inertia(d, m, o),
            )
            if key == "qpos0":
                check("body mass", n, m.body_mass[b], m.body_mass[o])
        for j in range(m.njnt):
            n = m.joint(j).name
            o_name = _other(n)
            if o_name is None or n.startswith("right-"):
                continue
            k = m.joint(o_name).id
            check(f"{key}: joint anchor", n, MIRROR @ d.xanchor[j], d.xanchor[k])
            if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                sg = sign[n]
                check(f"{key}: joint axis (signed)", n, -sg * (MIRROR @ d.xaxis[j]), d.xaxis[k])
                if key == "home":
                    check(
                        "home: joint position (signed)",
                        n,
                        sg * d.qpos[m.jnt_qposadr[j]],
                        d.qpos[m.jnt_qposadr[k]],
                    )
                if key == "qpos0":
                    check("joint range (signed)", n, np.sort(sg * m.jnt_range[j]), m.jnt_range[k])
                    check(
                        "joint spring rest (signed)",
                        n,
                        sg * m.qpos_spring[m.jnt_qposadr[j]],
                        m.qpos_spring[m.jnt_qposadr[k]],
                    )
            if key == "qpos0":
                for attr in ("jnt_stiffness", "jnt_limited"):
                    check(attr, n, getattr(m, attr)[j], getattr(m, attr)[k])
                da, db = m.jnt_dofadr[j], m.jnt_dofadr[k]
                nd = 3 if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL else 1
                for attr in ("dof_damping", "dof_armature", "dof_frictionloss"):
                    check(attr, n, getattr(m, attr)[da : da + nd], getattr(m, attr)[db : db + nd])
        # equality anchors: each connect's two anchor points in the world
        for e in range(m.neq):
            b1, b2 = int(m.eq_obj1id[e]), int(m.eq_obj2id[e])
            n1 = m.body(b1).name
            if not n1.startswith("left-"):
                continue
            f = [k for k in range(m.neq) if m.eq_obj1id[k] == mm.body[b1] and m.eq_obj2id[k] == mm.body[b2]]
            if not f:
                rows.append({"what": "equality", "name": n1, "size": float("inf"), "left": [], "right": []})
                continue
            g = f[0]
            for i, (bl, br, off) in enumerate(((b1, mm.body[b1], 0), (b2, mm.body[b2], 3))):
                pl = d.xpos[bl] + d.xmat[bl].reshape(3, 3) @ m.eq_data[e, off : off + 3]
                pr = d.xpos[br] + d.xmat[br].reshape(3, 3) @ m.eq_data[g, off : off + 3]
                check(f"{key}: connect anchor {i + 1}", f"{n1}-{m.body(b2).name}", MIRROR @ pl, pr)
        # geoms, per body in order
        for b in range(1, m.nbody):
            o = int(mm.body[b])
            if o < b:
                continue
            gl = [g for g in range(m.ngeom) if m.geom_bodyid[g] == b]
            gr = [g for g in range(m.ngeom) if m.geom_bodyid[g] == o]
            if len(gl) != len(gr):
                rows.append(
                    {
                        "what": "geom count",
                        "name": m.body(b).name,
                        "size": abs(len(gl) - len(gr)),
                        "left": [len(gl)],
                        "right": [len(gr)],
                    }
                )
                continue
            if o == b:  # a centre body: pair each geom with the one at its mirror image
                pw = d.geom_xpos[gl] @ MIRROR
                gr = [gl[int(np.argmin(np.linalg.norm(d.geom_xpos[gl] - p, axis=1)))] for p in pw]
            for i, (a, c) in enumerate(zip(gl, gr, strict=True)):
                n = f"{m.body(b).name}#{i}"
                check(f"{key}: geom position", n, MIRROR @ d.geom_xpos[a], d.geom_xpos[c])
                if key == "qpos0":
                    check("geom size", n, m.geom_size[a], m.geom_size[c])
                    # the legs' collision filter swaps (contype, conaffinity) left to right: a
                    # symmetric pair (left collides with right either way), compared as a set
                    check(
                        "geom contype/conaffinity (as a set)",
                        n,
                        sorted([m.geom_contype[a], m.geom_conaffinity[a]]),
                        sorted([m.geom_contype[c], m.geom_conaffinity[c]]),
                    )
                    check("geom friction", n, m.geom_friction[a], m.geom_friction[c])
        for s in range(m.nsite):
            check(
                f"{key}: site position (self-mirror)", m.site(s).name, MIRROR @ d.site_xpos[s], d.site_xpos[s]
            )
    for a in range(m.nu):
        n = m.actuator(a).name
        if not n.startswith("left-"):
            continue
        o = int(mm.actuator[a])
        check("actuator gear", n, m.actuator_gear[a], m.actuator_gear[o])
        check(
            "actuator ctrlrange (signed)",
            n,
            np.sort(mm.actuator_sign[a] * m.actuator_ctrlrange[a]),
            m.actuator_ctrlrange[o],
        )
    return rows


def mirror_qpos(m: mujoco.MjModel, mm: MirrorMap, q: FloatArray, ref: FloatArray) -> FloatArray:
    """The mirror of ``q``'s pelvis and hinges (balls taken from ``ref``: the loops close them)."""
    out = ref.copy()
    out[0:3] = (q[0], -q[1], q[2])
    out[3:7] = (q[3], -q[4], q[5], -q[6])
    out[mm.hinge_mirror_qadr] = mm.hinge_sign * q[mm.hinge_qadr]
    return out


@dataclass
class Trace:
    """Per-tick record of one run: the compared quantities (names, values) and the WalkLog."""

    names: list[str]
    values: FloatArray  # (ticks, quantities)
    torques: FloatArray  # (ticks, nu)
    stance: NDArray[np.int64]  # 0 stand / DSP, 1 left SSP, 2 right SSP
    log: WalkLog


def _quantity_names(m: mujoco.MjModel, mm: MirrorMap) -> list[str]:
    names = ["pelvis x", "pelvis y", "pelvis z", "pelvis roll", "pelvis pitch", "pelvis yaw"]
    names += ["pelvis vx", "pelvis vy", "pelvis vz", "pelvis wx", "pelvis wy", "pelvis wz"]
    names += [f"q {n}" for n in mm.hinge_names] + [f"qd {n}" for n in mm.hinge_names]
    names += [f"body {m.body(b).name} {c}" for b in range(1, m.nbody) for c in "xyz"]
    return names


def _quantities(m: mujoco.MjModel, d: mujoco.MjData, mm: MirrorMap, mirrored: bool) -> FloatArray:
    """Pelvis pose (ZYX angles) and twist, hinge positions and rates, bodies' world positions; with
    ``mirrored`` those of the mirror image of the state (y -> -y, left <-> right)."""
    w, x, y, z = d.qpos[3:7]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    pel = np.array([*d.qpos[0:3], roll, pitch, yaw, *d.qvel[0:6]])
    q, qd = d.qpos[mm.hinge_qadr], d.qvel[mm.hinge_dadr]
    xp = d.xpos[1:].copy()
    if mirrored:
        pel = pel * np.array([1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1])  # body-frame omega: (-wx, wy, -wz)
        # the mirrored state's hinge i is sign_i * (this state's mirror hinge of i)
        q = mm.hinge_sign * d.qpos[mm.hinge_mirror_qadr]
        qd = mm.hinge_sign * d.qvel[mm.hinge_mirror_dadr]
        xp = d.xpos[mm.body[1:]] @ MIRROR
    return np.concatenate([pel, q, qd, xp.ravel()])


def symmetrised_model(m: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``m`` (in memory; the model files are not touched) made left/right symmetric: the
    pelvis COM and inertia replaced by their mirror-symmetric parts, and every right body's COM,
    inertia and geom positions set to the mirror images of the left ones (at ``qpos0``)."""
    s = copy.deepcopy(m)
    d = mujoco.MjData(s)
    mujoco.mj_forward(s, d)
    mm = mirror_map(s)

    def set_inertia(b: int, com_w: FloatArray, inertia_w: FloatArray) -> None:
        R = d.xmat[b].reshape(3, 3)
        s.body_ipos[b] = R.T @ (com_w - d.xpos[b])
        evals, evecs = np.linalg.eigh(R.T @ inertia_w @ R)
        if np.linalg.det(evecs) < 0:
            evecs[:, 0] *= -1
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, evecs.ravel())
        s.body_inertia[b], s.body_iquat[b] = evals, q

    for b in range(1, s.nbody):
        o = int(mm.body[b])
        if o == b:  # centre body: its symmetric part
            com = d.xipos[b].copy()
            com[1] = 0.0
            inertia = _world_inertia(d, s, b)
            set_inertia(b, com, 0.5 * (inertia + MIRROR @ inertia @ MIRROR))
        elif s.body(b).name.startswith("left-"):
            set_inertia(o, MIRROR @ d.xipos[b], MIRROR @ _world_inertia(d, s, b) @ MIRROR)
            gl = [g for g in range(s.ngeom) if s.geom_bodyid[g] == b]
            gr = [g for g in range(s.ngeom) if s.geom_bodyid[g] == o]
            R = d.xmat[o].reshape(3, 3)
            for a, c in zip(gl, gr, strict=True):
                s.geom_pos[c] = R.T @ (MIRROR @ d.geom_xpos[a] - d.xpos[o])
    return s


def _mirror_balls(m: mujoco.MjModel, d: mujoco.MjData) -> None:
    """Set each right ball joint so that its child body's world rotation is the mirror image of the
    left one's, relative to both at ``qpos0``: ``R_r = M R_l M C`` with ``C = (M R_l0 M)^T R_r0``."""
    d0 = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d0)
    mujoco.mj_kinematics(m, d)
    for j in range(m.njnt):
        n = m.joint(j).name
        if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_BALL or not n.startswith("right-"):
            continue
        k = m.joint(_other(n) or n).id
        bl, br = int(m.jnt_bodyid[k]), int(m.jnt_bodyid[j])
        C = (MIRROR @ d0.xmat[bl].reshape(3, 3) @ MIRROR).T @ d0.xmat[br].reshape(3, 3)
        Rr = MIRROR @ d.xmat[bl].reshape(3, 3) @ MIRROR @ C
        parent = int(m.body_parentid[br])
        F = d.xmat[parent].reshape(3, 3) @ _quat_mat(m.body_quat[br])
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, (F.T @ Rr).ravel())
        a = m.jnt_qposadr[j]
        d.qpos[a : a + 4] = q
    mujoco.mj_kinematics(m, d)


def _quat_mat(q: FloatArray) -> FloatArray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, float))
    return R.reshape(3, 3)


def _run(m: mujoco.MjModel, cfg: WalkConfig, mm: MirrorMap, mirrored: bool, mirror_start: bool) -> Trace:
    warm_up(m)
    backend = MujocoBackend(m)
    ctl = CassieController(m, controller_config(cfg))
    n = round(cfg.duration / backend.dt_s)
    rec = WalkRecorder(m, backend, n, 1)
    d = backend.data
    est = TruthEstimator()
    obs0 = backend.reset()
    if mirror_start:  # the right leg put at the mirror of the left one (the keyframe's right leg dropped)
        q = d.qpos.copy()
        left = [i for i, nm in enumerate(mm.hinge_names) if nm.startswith("left-")]
        for i in left:
            d.qpos[mm.hinge_mirror_qadr[i]] = mm.hinge_sign[i] * q[mm.hinge_qadr[i]]
        d.qpos[1], d.qpos[4], d.qpos[6] = 0.0, 0.0, 0.0
        d.qpos[3:7] /= np.linalg.norm(d.qpos[3:7])
        _mirror_balls(m, d)
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        obs0 = backend.observe()
    vals, tq, st = [], [], []
    fall: list[float] = []

    def on_tick(i: int, obs: Observation, cmd: Command, info: Any) -> None:
        rec.tick(i, obs, cmd, info)
        vals.append(_quantities(m, d, mm, mirrored))
        tau = np.asarray(cmd.torques_nm, float)
        tq.append(mm.actuator_sign * tau[mm.actuator] if mirrored else tau.copy())
        s = 0 if info.stance is None else (1 if info.stance.name == "LEFT" else 2)
        st.append((3 - s if s else 0) if mirrored else s)

    def after(i: int, obs: Observation) -> bool:
        if d.qpos[2] < 0.55:
            fall.append(float(d.time))
            return True
        return False

    run_loop(backend, est, ctl, n, LoopHooks(on_tick, after), first=est.reset(obs0))
    log = rec.log(cfg, torque_limits_nm(m), 0.0, fall[0] if fall else None, None)
    return Trace(_quantity_names(m, mm), np.array(vals), np.array(tq), np.array(st), log)


def run_pair(
    cfg: WalkConfig,
    b_first: str | None = None,
    mirror_start: bool = False,
    symmetric_model: bool = False,
    b_sets: Sequence[tuple[str, Any]] = (),
) -> dict[str, Any]:
    """Run ``cfg`` (A) and its mirror (B: vy -> -vy, first stance ``b_first``, None: the other leg
    than A's, i.e. the exact mirror, which ``first_stance="command-side"`` gives); the divergence of A
    from the mirror image of B, per tick (``symmetric_model``: on :func:`symmetrised_model`;
    ``b_sets``: dotted-key assignments for B only, e.g. the sagittal P2 orbit's phase)."""
    import dataclasses

    m = load_model(cfg.robot.model)
    if symmetric_model:
        m = symmetrised_model(m)
    mm = mirror_map(m)
    first_a = first_stance_of(cfg.first_stance, cfg.velocity).name.lower()
    if b_first is None:
        b_first = "right" if first_a == "left" else "left"
    cb = dataclasses.replace(cfg, velocity=(cfg.velocity[0], -cfg.velocity[1]), first_stance=b_first)  # type: ignore[arg-type]
    for key, value in b_sets:
        cb = set_dotted(cb, key, value)
    a = _run(m, cfg, mm, False, mirror_start)
    b = _run(m, cb, mm, True, mirror_start)
    n = min(len(a.values), len(b.values))
    diff = np.abs(a.values[:n] - b.values[:n])
    dt = a.log.t[1] - a.log.t[0]
    per_tick = diff.max(axis=1)
    out: dict[str, Any] = {
        "composition": a.log.config.name,
        "command": list(cfg.velocity),
        "a_first": first_a,
        "b_first": b_first,
        "mirror_start": mirror_start,
        "symmetric_model": symmetric_model,
        "b_sets": [list(x) for x in b_sets],
        "ticks": n,
    }
    for thr in (1e-9, 1e-6, 1e-3, 1e-2):
        idx = np.nonzero(per_tick > thr)[0]
        if idx.size == 0:
            out[f"first_over_{thr:g}"] = None
            continue
        i = int(idx[0])
        k = int(np.argmax(diff[i]))
        tqd = np.abs(a.torques[i] - b.torques[i]).max()
        out[f"first_over_{thr:g}"] = {
            "t": round(float(a.log.t[i]), 4),
            "tick": i,
            "quantity": a.names[k],
            "size": float(diff[i, k]),
            "torque_diff_nm": float(tqd),
        }
    tq = np.abs(a.torques[:n] - b.torques[:n]).max(axis=1)
    idx = np.nonzero(tq > 1e-9)[0]
    out["torque_first_over_1e-9"] = (
        None if idx.size == 0 else {"t": round(float(a.log.t[idx[0]]), 4), "size": float(tq[idx[0]])}
    )
    sd = np.nonzero(a.stance[:n] != b.stance[:n])[0]
    out["stance_first_differs"] = None if sd.size == 0 else round(float(a.log.t[sd[0]]), 4)
    # divergence over time: the largest pelvis y / yaw and body-position difference per second
    ib = [i for i, nm in enumerate(a.names) if nm.startswith("body ")]
    out["body_position_diff_m_per_s"] = [
        float(diff[int(k / dt) : int((k + 1) / dt), ib].max()) for k in range(int(n * dt))
    ]
    for w in (2.0, 4.0):
        va, vb = a.log.final_velocity(w), b.log.final_velocity(w)
        out[f"last_{w:.0f}s"] = {
            "a": [round(x, 4) for x in va],
            "b": [round(x, 4) for x in vb],
            "dvx": round(abs(va[0] - vb[0]), 4),
            "dvy_mirrored": round(abs(va[1] + vb[1]), 4),
        }
    out["fell"] = [a.log.fall_time_s, b.log.fall_time_s]
    return out
