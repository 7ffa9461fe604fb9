"""The walk loop's fast paths give the same run: the loop's ``advance`` / ``sense`` path against
``estimator.update(backend.step(...))``, the compiled row copies of the recorder and the estimation
monitor against the values they copy (:class:`hlip.sim.rows.RowCopier`)."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from numpy.typing import ArrayLike

from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.robots.cassie.model import load_model
from hlip.robots.observation import Command, Observation
from hlip.sim.backend import MujocoBackend
from hlip.sim.estimators import EstimatorConfig, InekfEstimator, make_estimator
from hlip.sim.estimators.evaluation import EstimationMonitor
from hlip.sim.log import WalkRecorder
from hlip.sim.loop import LoopHooks, run_loop
from hlip.sim.rows import RowCopier


def test_row_copier_copies_each_source_into_its_row() -> None:
    a = np.arange(3.0)
    b = np.array([True, False])
    m = np.arange(9.0).reshape(3, 3)
    da, db, dm = np.zeros((4, 3)), np.zeros((4, 2), bool), np.zeros((4, 3, 3))
    rc = RowCopier([(a, da), (b, db), (m, dm)])
    rc.copy(2)
    a += 10.0
    b[:] = ~b
    rc.copy(3)
    assert np.array_equal(da[2], [0, 1, 2]) and np.array_equal(da[3], [10, 11, 12])
    assert np.array_equal(db[2], [True, False]) and np.array_equal(db[3], [False, True])
    assert np.array_equal(dm[2], m) and not da[:2].any() and not dm[:2].any()
    with pytest.raises(IndexError):
        rc.copy(4)
    with pytest.raises(ValueError):
        RowCopier([(np.zeros(3), np.zeros((4, 2)))])  # a row of another size
    with pytest.raises(ValueError):
        RowCopier([(np.zeros(3, np.int32), np.zeros((4, 3)))])  # another dtype


class _NoAdvance:
    """The backend without ``advance``: the loop takes ``estimator.update(backend.step(...))``."""

    def __init__(self, b: MujocoBackend) -> None:
        self.b, self.dt_s = b, b.dt_s

    def reset(self) -> Observation:
        return self.b.reset()

    def step(self, torques_nm: ArrayLike) -> Observation:
        return self.b.step(torques_nm)

    def observe(self) -> Observation:
        return self.b.observe()


def _run(fast: bool, n: int) -> tuple[list[Observation], Any, Any]:
    model = load_model()
    backend = MujocoBackend(model)
    est = make_estimator(EstimatorConfig(name="inekf"), backend)  # noisy sensors, momentum detector
    assert isinstance(est, InekfEstimator)
    ctl = CassieController(model, ControllerConfig(stand_time_s=0.05, sway_time_s=0.05))
    rec = WalkRecorder(model, backend, n)
    mon = EstimationMonitor(model, backend.data, n)
    seen: list[Observation] = []

    def on_tick(i: int, obs: Observation, cmd: Command, info: Any) -> None:
        rec.tick(i, obs, cmd, info)

    def after_step(i: int, obs: Observation) -> bool:
        assert est.core is not None
        mon.record(est.core, obs)
        # the monitor's row holds what it copies, now
        d, f = backend.data, est.core.filter
        k = mon.k - 1
        assert np.array_equal(mon._R_hat[k], f.R) and np.array_equal(mon._p_imu_hat[k], f.p)
        assert np.array_equal(mon._quat[k], d.qpos[3:7]) and np.array_equal(mon._p[k], d.qpos[0:3])
        assert np.array_equal(mon.detected_contact[k], est.core.contact.contact)
        seen.append(obs)
        return False

    loop_backend: Any = backend if fast else _NoAdvance(backend)
    run_loop(loop_backend, est, ctl, n, LoopHooks(on_tick, after_step))
    return seen, rec.log(None, np.ones(model.nu), 1.0, None), mon  # type: ignore[arg-type]


def test_the_loops_sense_path_is_the_update_path() -> None:
    """0.25 s from rest into stepping: every observation, the log's rows and the monitor's rows
    are identical (bit for bit) whether the loop skips the backend's sample or not."""
    n = 500
    fast, log_f, mon_f = _run(True, n)
    slow, log_s, mon_s = _run(False, n)
    for a, b in zip(fast, slow, strict=True):
        for f in ("q_joints_rad", "qd_joints_rad_s", "quat_pelvis_wxyz", "v_pelvis_in_world_m_s"):
            assert np.array_equal(getattr(a, f), getattr(b, f)), f
    for f in ("t", "qpos", "qvel", "torques", "com_position", "com_velocity", "pelvis_height"):
        assert np.array_equal(getattr(log_f, f), getattr(log_s, f)), f
    assert log_f.qpos.shape[0] == n and np.any(log_f.qvel != 0.0)
    for f in ("verr", "_R_hat", "_p_imu_hat", "_quat", "_p", "detected_contact", "truth_contact"):
        assert np.array_equal(getattr(mon_f, f), getattr(mon_s, f)), f
    # the recorder's rows are the state they copy: the pelvis height column is qpos[:, 2]
    assert np.array_equal(log_f.pelvis_height, log_f.qpos[:, 2])


def test_compiled_rows_equal_the_numpy_rows() -> None:
    """The recorder's and the monitor's compiled rows (:func:`hlip.sim.rows.log_row`,
    :func:`~hlip.sim.rows.monitor_row`) hold, bit for bit, what the numpy code they replace
    computed: the COM velocity by the bindings' ``mj_jacSubtreeCom`` and ``np.dot``, the torques
    and the scalar columns, the velocity error and the truth contacts by the Python loop over the
    contact list (0.4 s from rest into stepping, noisy sensors: contacts change)."""
    import mujoco

    n = 800
    model = load_model()
    backend = MujocoBackend(model)
    est = make_estimator(EstimatorConfig(name="inekf"), backend)
    assert isinstance(est, InekfEstimator)
    ctl = CassieController(model, ControllerConfig(stand_time_s=0.05, sway_time_s=0.05))
    rec = WalkRecorder(model, backend, n)
    mon = EstimationMonitor(model, backend.data, n)
    d = backend.data
    jac = np.zeros((3, model.nv))
    cv, tau, scal = np.zeros((n, 3)), np.zeros((n, model.nu)), np.zeros((n, 8))
    verr, truth = np.zeros((n, 3)), np.zeros((n, 2), bool)
    world = set(np.flatnonzero(np.asarray(model.geom_bodyid) == 0).tolist())
    feet = mon._feet

    def on_tick(i: int, obs: Observation, cmd: Command, info: Any) -> None:
        mujoco.mj_jacSubtreeCom(model, d, jac, 1)
        cv[i] = jac @ d.qvel
        tau[i] = cmd.torques_nm
        qp = info.qp
        scal[i] = (
            d.time, info.tick_s, info.domain, -1 if info.stance is None else info.stance,
            True if qp is None else qp.ok, 0.0 if qp is None else qp.delta,
            0.0 if qp is None else qp.problem.V, False if qp is None else qp.clf_active,
        )  # fmt: skip
        rec.tick(i, obs, cmd, info)

    def after_step(i: int, obs: Observation) -> bool:
        assert est.core is not None
        verr[i] = obs.v_pelvis_in_world_m_s - d.qvel[0:3]
        for a, b in d.contact.geom.tolist():
            for s, f in enumerate(feet):
                truth[i, s] |= (a == f and b in world) or (b == f and a in world)
        mon.record(est.core, obs)
        return False

    run_loop(backend, est, ctl, n, LoopHooks(on_tick, after_step))
    log = rec.log(None, np.ones(model.nu), 1.0, None)  # type: ignore[arg-type]
    assert np.array_equal(log.com_velocity, cv) and np.any(cv != 0.0)
    assert np.array_equal(log.torques, tau) and np.any(tau != 0.0)
    cols = (
        log.t,
        log.controller_s,
        log.domain,
        log.stance,
        log.qp_ok,
        log.qp_delta,
        log.clf_value,
        log.clf_active,
    )
    for j, col in enumerate(cols):
        assert np.array_equal(col, scal[:, j].astype(col.dtype)), j
    assert len(set(log.domain.tolist())) >= 2 and np.any(log.qp_delta != 0.0)
    assert np.array_equal(mon.verr, verr) and np.array_equal(mon.truth_contact, truth)
    assert truth.any() and not truth.all()


def _minor_faults() -> int:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def test_the_recorders_rows_are_resident_from_construction() -> None:
    """The rule of :func:`hlip.sim.rows.resident_zeros`: the recorder's and the monitor's per-tick
    arrays are written at construction, so filling all their rows (20000 ticks, 10 s of the walk)
    takes (almost) no page fault (allocated by ``np.zeros``, lazily mapped, the same rows took
    about 2350 here)."""
    from hlip.sim.rows import log_row, monitor_row

    n = 20000
    model = load_model()
    backend = MujocoBackend(model)
    backend.reset()
    est = make_estimator(EstimatorConfig(name="inekf"), backend)
    assert isinstance(est, InekfEstimator)
    est.reset(backend.observe())
    assert est.core is not None
    rec = WalkRecorder(model, backend, n)
    mon = EstimationMonitor(model, backend.data, n)
    mon._bind(est.core)
    assert mon._rows is not None
    tau, v, geom = np.zeros(model.nu), np.zeros(3), mon._no_contacts
    z, C, u = np.ones(3), np.ones((2, 3)), np.ones(2)
    rows = (rec._rows.table, rec._table, mon._rows.table, mon._table)
    for k in range(2):  # compiled or loaded, and their first pages, before counting
        log_row(rows[0], rows[1], k, tau, 0.0, 0.0, 0, -1, True, 0.0, 0.0, -1, z, C, u, 1)
        monitor_row(rows[2], rows[3], k, v, geom)
    f0 = _minor_faults()
    for k in range(n):
        log_row(rows[0], rows[1], k, tau, 0.0, 0.0, 0, -1, True, 0.0, 0.0, -1, z, C, u, 1)
        monitor_row(rows[2], rows[3], k, v, geom)
    faults = _minor_faults() - f0
    assert faults <= 10, faults
    assert np.array_equal(rec.rec["qpos"][n - 1], backend.data.qpos)  # the rows were written


def test_the_logs_clf_active_is_the_qp_results_at_the_threshold() -> None:
    """``log_row``'s ``clf_active`` (numpy's ``ddot`` called from compiled code) against
    ``QPResult.clf_active``'s formula in numpy, on random 21-vectors with ``u`` put at the
    threshold (the last ``u`` whose margin passes and the next float): a dot rounded otherwise by
    one unit flips one of the two, as a dot summed in order does for some of these cases."""
    from hlip.planner.compensation_kernel import numpy_blas_routine
    from hlip.sim.rows import log_row
    from hlip.wbc.qp import CLF_ACTIVE_TOL

    if not numpy_blas_routine("ddot"):
        pytest.skip("numpy's bundled OpenBLAS not found: the recorder takes the property")
    model = load_model()
    backend = MujocoBackend(model)
    rec = WalkRecorder(model, backend, 4)
    rows = (rec._rows.table, rec._table)
    rng = np.random.default_rng(3)
    tau = np.zeros(model.nu)

    def python(c: np.ndarray, z: np.ndarray, u: float) -> bool:  # QPResult.clf_active, ok
        return float(u - c @ z) <= CLF_ACTIVE_TOL * max(1.0, abs(u))

    flips = 0
    for _ in range(400):
        C, z = rng.standard_normal((3, 21)), np.abs(rng.standard_normal(21)) + 0.5
        C[2] = np.abs(C[2]) + 0.5  # a dot above 5: |u| > 1, the threshold's scale u
        d = float(C[2] @ z)
        u = d / (1.0 - CLF_ACTIVE_TOL)
        for _ in range(64):  # (a few units of u from the estimate)
            if not python(C[2], z, u):
                break
            u = float(np.nextafter(u, np.inf))
        for _ in range(128):
            if python(C[2], z, u):
                break
            u = float(np.nextafter(u, -np.inf))
        assert python(C[2], z, u) and not python(C[2], z, float(np.nextafter(u, np.inf)))
        for uu in (u, float(np.nextafter(u, np.inf))):
            uv = np.array([0.0, 0.0, uu])
            assert log_row(*rows, 1, tau, 0.0, 0.0, 0, -1, True, 0.0, 0.0, -1, z, C, uv, 2)
            assert bool(rec._B[1, 1]) == python(C[2], z, uu)
        naive = sum(float(a) * float(b) for a, b in zip(C[2], z, strict=True))
        flips += (u - naive <= CLF_ACTIVE_TOL * max(1.0, abs(u))) != python(C[2], z, u)
    assert flips > 0  # the cases are this sensitive
    # not ok: inactive; clf given: as given; other strides: left to the caller
    assert log_row(*rows, 1, tau, 0.0, 0.0, 0, -1, False, 0.0, 0.0, -1, z, C, uv, 2) and not rec._B[1, 1]
    assert log_row(*rows, 1, tau, 0.0, 0.0, 0, -1, True, 0.0, 0.0, 1, z, C, uv, 2) and rec._B[1, 1]
    assert not log_row(*rows, 1, tau, 0.0, 0.0, 0, -1, True, 0.0, 0.0, -1, z, np.asfortranarray(C), uv, 2)
