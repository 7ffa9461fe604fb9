"""The contact detector: the spring-load estimate against MuJoCo's contact forces, and the
hysteresis state machine on synthetic loads."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from hlip.robots.cassie import spec as cst
from hlip.robots.cassie.closed_chain import MEASURED_JOINTS, ChainSolution, ClosedChainSolver
from hlip.robots.cassie.contact import ContactConfig, ContactDetector
from hlip.robots.cassie.controller import CassieController
from hlip.robots.cassie.model import load_model
from hlip.sim.backend import MujocoBackend
from hlip.sim.loop import warm_up
from hlip.sim.walk import WalkConfig, controller_config

SHIN = MEASURED_JOINTS.index("shin")
TARSUS = MEASURED_JOINTS.index("tarsus")


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return load_model()


def test_spring_load_matches_mujoco_contact_forces_standing(model: mujoco.MjModel) -> None:
    """Standing in double support (controller on truth, 2 s into a 3 s stand): the per-foot
    vertical loads from the springs are within 25 % of MuJoCo's foot contact forces (world z), with
    either loop model (measured: rigid 301 N, compliant 217 N, MuJoCo 252 N per foot)."""
    warm_up(model)
    b = MujocoBackend(model)
    ctl = CassieController(model, controller_config(WalkConfig(duration=3.0, stand_time=3.0)))
    obs = b.reset()
    for _ in range(4000):
        cmd, _ = ctl.step(obs)
        obs = b.step(cmd.torques_nm)
    d = b.data
    mujoco.mj_forward(model, d)
    det = ContactDetector(model, ContactConfig())
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, d.qpos[3:7])
    loads = {}
    for compliant in (False, True):
        cc = ClosedChainSolver(model, compliant=compliant)
        sol = cc.solve(d.qpos[cc.meas_qadr], d.qvel[cc.meas_dof])
        loads[compliant] = det.vertical_load_n(sol, d.qpos[cc.meas_qadr], R.reshape(3, 3))
    f6 = np.zeros(6)
    fz = np.zeros(2)
    for k in range(d.ncon):
        for leg, g in enumerate(cst.foot_collision_geom(model, s) for s in cst.SIDES):
            if g in (d.contact[k].geom1, d.contact[k].geom2):
                mujoco.mj_contactForce(model, d, k, f6)  # contact frame -> world, z component
                fz[leg] += (d.contact[k].frame.reshape(3, 3).T @ f6[:3])[2]
    assert np.all(fz > 50.0)  # both feet loaded
    for load in loads.values():
        assert np.all(np.abs(load - fz) < 0.25 * fz), (loads, fz)


def _solution_with_load(
    det: ContactDetector, load_n: tuple[float, float]
) -> tuple[ChainSolution, np.ndarray]:
    """A synthetic chain solution whose spring-load estimate is ``load_n``: the shin column of the
    foot Jacobian points up with a 0.5 m arm, the tarsus column along x, no heel spring."""
    n = len(MEASURED_JOINTS)
    jac = np.zeros((2, 3, n))
    jac[:, 2, SHIN] = 0.5
    jac[:, 0, TARSUS] = 0.5
    q = np.zeros(2 * n)
    for leg in range(2):
        q[n * leg + SHIN] = load_n[leg] * 0.5 / det.k_shin[leg]
    sol = ChainSolution(
        q_joints_rad=np.zeros(28),
        qd_joints_rad_s=np.zeros(26),
        foot_in_pelvis_m=np.zeros((2, 3)),
        foot_jac_measured=jac,
        heel_jac_measured=np.zeros((2, n)),
        heel_spring_rad=np.zeros(2),
        residual_m=0.0,
        iterations=0,
    )
    return sol, q


def test_hysteresis_debounce_and_minimum_air_time(model: mujoco.MjModel) -> None:
    cfg = ContactConfig()
    det = ContactDetector(model, cfg, in_contact=True)
    dt = det.dt_s
    eye = np.eye(3)
    tau = np.zeros(2)
    sol, q = _solution_with_load(det, (2.0 * det.load_on, 0.5 * (det.load_on + det.load_off)))
    assert np.allclose(
        det.vertical_load_n(sol, q, eye), [2.0 * det.load_on, 0.5 * (det.load_on + det.load_off)]
    )
    for _ in range(100):  # between the thresholds: stays in contact (hysteresis)
        det.update(sol, q, eye, tau)
    assert det.contact.tolist() == [True, True]
    sol, q = _solution_with_load(det, (2.0 * det.load_on, 0.5 * det.load_off))
    n_deb = round(cfg.liftoff_debounce_s / dt)
    for _ in range(n_deb - 1):
        det.update(sol, q, eye, tau)
    assert det.contact.tolist() == [True, True]  # not yet: the debounce
    det.update(sol, q, eye, tau)
    assert det.contact.tolist() == [True, False]
    # a load above load_on right after lift-off is ignored until min_air_s has passed
    sol, q = _solution_with_load(det, (2.0 * det.load_on, 2.0 * det.load_on))
    n_air = round(cfg.min_air_s / dt)
    for _ in range(n_air - 2):
        det.update(sol, q, eye, tau)
    assert not det.contact[1]
    for _ in range(3):
        det.update(sol, q, eye, tau)
    assert det.contact[1]


def test_foot_impact_cue_fires_on_an_unexplained_foot_torque(model: mujoco.MjModel) -> None:
    """In the air with no spring load, a foot acceleration that the commanded torque does not
    explain (tau_res above 0.2 m g l_foot) is a touchdown; one that it explains is not."""
    det = ContactDetector(model, ContactConfig(min_air_s=0.0), in_contact=False)
    eye = np.eye(3)
    sol, q = _solution_with_load(det, (0.0, 0.0))
    n = len(MEASURED_JOINTS)
    foot = MEASURED_JOINTS.index("foot")
    dt = det.dt_s
    acc = 2.0 * det.impact_on / det.i_foot[0]  # joint acceleration of twice the threshold torque
    for k in range(6):  # constant acceleration, explained by the commanded torque
        qq = q.copy()
        qq[foot] = qq[n + foot] = 0.5 * acc * (k * dt) ** 2
        tau = np.full(2, det.i_foot[0] * acc + det.b_foot[0] * acc * k * dt)
        det.update(sol, qq, eye, tau)
    assert det.contact.tolist() == [False, False]
    k = 6  # both feet continue, the left with an unexplained extra displacement
    qq[foot] = qq[n + foot] = 0.5 * acc * (k * dt) ** 2
    qq[foot] += 0.5 * acc * dt * dt * 4
    tau = np.full(2, det.i_foot[0] * acc + det.b_foot[0] * acc * k * dt)
    det.update(sol, qq, eye, tau)
    assert det.contact.tolist() == [True, False]


def test_momentum_observer_load_against_mujoco_stance_and_swing(model: mujoco.MjModel) -> None:
    """Controller on truth, ideal sensors, 2 s (stand, first steps): the momentum detector's foot
    load follows MuJoCo's contact force in stance and stays near zero in swing, where the
    quasi-static spring balance reads the swing leg's inertia as load (measured: stance median
    ratio 0.84; swing |F_z| 99th percentile 31 N momentum, 65 N spring; docs/estimation.md)."""
    from hlip.robots.cassie.contact_momentum import MomentumContactDetector
    from hlip.robots.cassie.sensors import SensorConfig
    from hlip.sim.estimators.cassie_inekf import CassieEstimator
    from hlip.sim.estimators.config import EstimatorConfig

    warm_up(model)
    b = MujocoBackend(model)
    ctl = CassieController(model, controller_config(WalkConfig(duration=2.0)))
    obs = b.reset()
    d = b.data
    mujoco.mj_forward(model, d)
    cfg = EstimatorConfig(name="inekf", sensors=SensorConfig(mode="ideal"))
    est = CassieEstimator(model, cfg, d, d.qpos[0:3].copy())
    assert isinstance(est.contact, MomentumContactDetector)
    spring = ContactDetector(model, ContactConfig(method="spring"))
    feet = [cst.foot_collision_geom(model, s) for s in cst.SIDES]
    n = 4000
    load, spring_load, fz = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))
    f6 = np.zeros(6)
    for i in range(n):
        cmd, _ = ctl.step(obs)
        obs = b.step(cmd.torques_nm)
        est.tick(d, cmd.torques_nm)
        load[i] = est.contact.load_n
        spring_load[i] = spring.vertical_load_n(est.chain.sol, est.sensors.frame.q_measured_rad, est.filter.R)
        for k in range(d.ncon):  # the sample's contacts (sensordata and contacts: the same state)
            for leg, g in enumerate(feet):
                if g in (d.contact[k].geom1, d.contact[k].geom2):
                    mujoco.mj_contactForce(model, d, k, f6)
                    fz[i, leg] += (d.contact[k].frame.reshape(3, 3).T @ f6[:3])[2]
    weight = est.contact.force_on / ContactConfig().force_on_weight
    stance = fz[200:] > 150.0
    ratio = load[200:][stance] / fz[200:][stance]
    assert stance.sum() > 500 and 0.75 < np.median(ratio) < 1.1, np.median(ratio)
    # swing: no MuJoCo contact within 20 ms either side
    air = np.zeros_like(stance)
    for leg in range(2):
        c = fz[:, leg] != 0.0
        near = np.convolve(c.astype(float), np.ones(81), mode="same") > 0
        air[:, leg] = ~near[200:]
    assert air.sum() > 300
    swing_m = np.percentile(np.abs(load[200:][air]), 99)
    swing_s = np.percentile(np.abs(spring_load[200:][air]), 99)
    assert swing_m < 0.15 * weight, swing_m  # below the 0.2 m g touchdown threshold
    assert swing_s > 1.5 * swing_m, (swing_s, swing_m)


def test_contact_config_rejects_bad_method_and_order() -> None:
    from hlip.errors import InvalidParameter

    with pytest.raises(InvalidParameter):
        ContactConfig(method="magic")  # type: ignore[arg-type]
    with pytest.raises(InvalidParameter):
        ContactConfig(observer_order=0)
    with pytest.raises(InvalidParameter):
        ContactConfig(force_on_weight=0.1, force_off_weight=0.2)


@pytest.mark.parametrize("path", ["by_contact", "filtered", "direct"])
def test_momentum_observer_torque_step_in_free_fall(model: mujoco.MjModel, path: str) -> None:
    """The robot falling freely (no contact; the simulator's state as the sample), a 100 N m step of
    the left knee command at 125 ms. The filtered form (``r_0 = i - tau``: the command passes the
    stages with the acceleration it causes), which the touchdown test reads (``observer_torque_path``
    "by_contact", the default, and "filtered"), keeps the left foot's load below 0.03 m g over the
    next 3 ms and declares no touchdown; the held-foot form (``s - tau`` at once, ``H[i]``), which
    "by_contact" reads for the lift-off only and "direct" for both, reads the step at once as a foot
    load above the 0.2 m g touchdown threshold (measured 105 N; the filtered form 3.0 N after the
    step, 4.4 N at most before it): with "direct" a touchdown
    in the air, the mechanism of main's touchdowns before contact where the controller switched
    domains early (docs/estimation.md)."""
    from hlip.robots.cassie.contact_momentum import MomentumContactDetector

    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key(cst.KEYFRAME_HOME).id)
    d.qpos[2] += 5.0  # far above the floor: no contact
    mujoco.mj_forward(model, d)
    chain = ClosedChainSolver(model, compliant=True)
    cfg = ContactConfig(observer_torque_path=path)  # type: ignore[arg-type]
    det = MomentumContactDetector(model, cfg, chain, in_contact=False)
    knee = cst.ACTUATORS.index(cst.joint("left", "knee"))
    gear = model.actuator_gear[:, 0]
    tau = np.zeros(model.nu)
    loads, held = [], []
    flags = []
    for k in range(257):
        if k == 250:
            tau[knee] = 100.0
        sol = chain.solve(d.qpos[chain.meas_qadr], d.qvel[chain.meas_dof])
        det.update(sol.q_joints_rad, sol.qd_joints_rad_s, d.qpos[3:7], d.qvel[0:3], d.qvel[3:6], tau)
        loads.append(det.load_n[0])
        held.append(det.load_held_n[0])
        flags.append(bool(det.contact[0]))
        d.ctrl[:] = tau / gear  # the sample, then the command of the step that starts at it
        mujoco.mj_step(model, d)
        assert d.ncon == 0
    load = np.abs(np.array(loads))
    small = 0.03 * det.force_on / cfg.force_on_weight  # 0.03 m g = 9.8 N
    assert load[20:250].max() < small, load[20:250].max()
    assert np.abs(np.array(held[20:250])).max() < small
    assert not any(flags[:250])
    if path != "filtered":  # ("filtered" reads its one form for both tests)
        assert held[251] > det.force_on, held[250:]
    if path == "direct":
        assert flags[-1]
    else:
        assert load[250:].max() < small, load[250:]
        assert not any(flags)


def test_momentum_state_machine_joint_stops_and_minimum_air_time() -> None:
    """The momentum detector's hysteresis on synthetic loads (0.5 ms ticks, one leg): lift-off after
    ``force_liftoff_debounce_s`` below ``force_off`` (read on the held-foot load); no touchdown inside
    ``min_air_s``; after it, ``force_on`` suffices, except while a joint of the leg is at its stop,
    where ``force_stop`` is needed (the stop's torque reads as ground reaction) and the fit without
    the stopped joints' rows must exceed ``force_on``."""
    from hlip.robots.cassie.contact_momentum import _state_machine

    dt, min_air, debounce = 5e-4, 0.1, 0.002
    on, off, stop_on = 65.0, 32.0, 160.0
    contact = np.array([True, False])
    t_state, t_low = np.zeros(2), np.zeros(2)
    free, stop = np.zeros(2, bool), np.array([True, False])

    def run(
        load: float,
        n: int,
        at_stop: np.ndarray = free,
        held: float | None = None,
        load_free: float | None = None,
    ) -> None:
        for _ in range(n):
            h = load if held is None else held
            lf = load if load_free is None else load_free
            _state_machine(
                np.array([load, 0.0]), np.array([h, 0.0]), contact, t_state, t_low, dt, min_air, debounce,
                on, off, stop_on, at_stop, np.array([lf, 0.0]),
            )  # fmt: skip

    run(10.0, 4, held=100.0)
    assert contact[0]  # the held-foot load decides the lift-off
    run(10.0, 3)
    assert contact[0]  # 1.5 ms below force_off: not yet (debounce 2 ms)
    run(10.0, 2)
    assert not contact[0]  # lift-off
    run(300.0, 150)
    assert not contact[0]  # 75 ms after the lift-off: inside min_air_s
    run(0.0, 60)
    run(100.0, 10, stop)
    assert not contact[0]  # a joint at its stop: 100 N is not enough
    run(300.0, 10, stop, load_free=50.0)
    assert not contact[0]  # at its stop, the fit without the stopped rows must read a load too
    run(200.0, 1, stop)
    assert contact[0]  # above force_stop
    run(0.0, 5)
    run(0.0, 200)
    assert not contact[0]
    run(100.0, 1)
    assert contact[0]  # off the stop, after min_air_s: force_on suffices
    assert not contact[1]


def test_legs_at_stop_flags_the_leg_of_a_joint_beyond_its_range(model: mujoco.MjModel) -> None:
    """``_legs_at_stop`` on the home keyframe: no leg at a stop; the left knee 0.02 rad past its
    upper stop flags the left leg only (margin 0.01 rad), the right foot crank (a passive joint)
    past its lower stop the right leg."""
    from hlip.robots.cassie.contact_momentum import MomentumContactDetector, _legs_at_stop

    chain = ClosedChainSolver(model, compliant=True)
    det = MomentumContactDetector(model, ContactConfig(), chain, in_contact=False)
    q = model.key(cst.KEYFRAME_HOME).qpos.copy()
    out = np.zeros(2, bool)
    _legs_at_stop(q, det._lim_qadr, det._lim_lo, det._lim_hi, det._lim_leg, out)
    assert out.tolist() == [False, False]
    knee = model.joint(cst.joint("left", "knee"))
    q[knee.qposadr[0]] = knee.range[1] + 0.02
    _legs_at_stop(q, det._lim_qadr, det._lim_lo, det._lim_hi, det._lim_leg, out)
    assert out.tolist() == [True, False]
    q = model.key(cst.KEYFRAME_HOME).qpos.copy()
    crank = model.joint(cst.joint("right", "foot-crank"))
    q[crank.qposadr[0]] = crank.range[0] - 0.02
    _legs_at_stop(q, det._lim_qadr, det._lim_lo, det._lim_hi, det._lim_leg, out)
    assert out.tolist() == [False, True]


def test_stop_free_fit_ignores_a_stop_torque_on_its_joint(model: mujoco.MjModel) -> None:
    """``_stop_free_loads`` on the home keyframe with a synthetic generalized force: a 200 N vertical
    force at the left foot reads 200 N in both fits (all rows kept: the full fit's); a 300 N m
    torque added on the left knee with the knee past its stop moves the full fit's ``F_z`` by more
    than 20 N, while the
    fit without the knee's row reads 200 N to 1e-6 N; with four of the seven rows at their stops
    the stop-free load is 0 (4 unknowns would fit any torque)."""
    from hlip.robots.cassie.contact_momentum import (
        MomentumContactDetector,
        _foot_loads,
        _stop_free_loads,
    )

    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key(cst.KEYFRAME_HOME).id)
    mujoco.mj_forward(model, d)
    chain = ClosedChainSolver(model, compliant=True)
    det = MomentumContactDetector(model, ContactConfig(), chain, in_contact=True)
    for _ in range(2):
        sol = chain.solve(d.qpos[chain.meas_qadr], d.qvel[chain.meas_dof])
        det.update(
            sol.q_joints_rad, sol.qd_joints_rad_s, d.qpos[3:7], d.qvel[0:3], d.qvel[3:6], np.zeros(model.nu)
        )
    op, jl_m = chain.loop_operator()
    nv = model.nv
    r = det._jacp[0].T @ np.array([0.0, 0.0, 200.0])
    static = np.zeros(nv)
    force, load, free = np.zeros((2, 3)), np.zeros(2), np.zeros(2)
    qpos = det._qpos.copy()

    def fits(gen: np.ndarray, q: np.ndarray) -> tuple[float, float]:
        args = (
            static,
            gen,
            op,
            jl_m,
            det.meas_dof,
            det.pas_dof,
            det._jacp,
            det._jacr,
            det._xaxis,
            det._foot_jnt,
        )
        _foot_loads(*args, force, load)
        _stop_free_loads(*args, q, det._row_qadr, det._row_lo, det._row_hi, load, free)
        return float(load[0]), float(free[0])

    full, stop_free = fits(r, qpos)
    assert abs(full - 200.0) < 1e-6 and abs(stop_free - 200.0) < 1e-6
    knee = model.joint(cst.joint("left", "knee"))
    r_knee = r.copy()
    r_knee[knee.dofadr[0]] += 300.0
    q_stop = qpos.copy()
    q_stop[knee.qposadr[0]] = knee.range[1] + 0.02
    full, stop_free = fits(r_knee, q_stop)
    assert abs(full - 200.0) > 20.0, full
    assert abs(stop_free - 200.0) < 1e-6, stop_free
    for name in ("hip-roll", "tarsus", "hip-yaw"):
        j = model.joint(cst.joint("left", name))
        q_stop[j.qposadr[0]] = j.range[0] - 0.02
    assert fits(r_knee, q_stop)[1] == 0.0


def test_contact_confidence_loosens_light_and_stopped_contacts() -> None:
    """``_contact_confidence``: no added covariance at or above the confidence load (both forms),
    ``noise^2`` at or below ``force_off`` or while the leg is at a stop, and in between
    ``(noise (1 - w))^2`` with ``w`` linear in the lower of the two loads; off with ``noise = 0``."""
    from hlip.robots.cassie.contact_momentum import _contact_confidence

    off, conf, noise = 32.0, 160.0, 0.05
    base = np.stack([np.eye(3) * 1e-6] * 2)

    def added(
        load: tuple[float, float], held: tuple[float, float], stop: tuple[bool, bool], s: float = noise
    ) -> tuple[np.ndarray, np.ndarray]:
        cov = base.copy()
        _contact_confidence(cov, np.array(load), np.array(held), np.array(stop), off, conf, s)
        return (cov - base)[:, 0, 0], cov - base

    a, full = added((200.0, 20.0), (300.0, 20.0), (False, False))
    assert a[0] == 0.0 and abs(a[1] - noise**2) < 1e-15
    assert np.allclose(full[:, 0, 1], 0.0) and np.allclose(full[:, 2, 2], full[:, 0, 0])
    a, _ = added((96.0, 500.0), (500.0, 500.0), (False, True))
    assert abs(a[0] - (noise * 0.5) ** 2) < 1e-15  # w = (96 - 32) / (160 - 32) = 0.5
    assert abs(a[1] - noise**2) < 1e-15  # at a stop: no trust in the load reading
    a, _ = added((500.0, 96.0), (96.0, 500.0), (False, False))
    assert abs(a[0] - (noise * 0.5) ** 2) < 1e-15 and abs(a[1] - (noise * 0.5) ** 2) < 1e-15
    assert np.all(added((0.0, 0.0), (0.0, 0.0), (True, True), 0.0)[0] == 0.0)


def test_solve4_matches_lapack_and_the_fit_its_least_squares() -> None:
    """The detector's 4 x 4 normal-equation solve (Gaussian elimination with partial pivoting, in
    place) against ``np.linalg.solve`` on random systems, including ones that need a row swap
    (a zero leading pivot), to 1e-12 relative; and the fit it serves is the least squares: the
    normal equations of a random 7 x 4 fit solved by it equal ``np.linalg.lstsq``."""
    from hlip.robots.cassie.contact_momentum import _solve4

    rng = np.random.default_rng(5)
    for k in range(200):
        a = rng.standard_normal((4, 4)) + 4.0 * np.eye(4) * (k % 2)
        if k % 3 == 0:
            a[0, 0] = 0.0  # the first pivot must come from another row
        b = rng.standard_normal(4)
        ab = np.column_stack([a, b])
        _solve4(ab)
        x = np.linalg.solve(a, b)
        np.testing.assert_allclose(ab[:, 4], x, rtol=0, atol=1e-12 * np.abs(x).max() * np.linalg.cond(a))
    A = rng.standard_normal((7, 4))
    f = rng.standard_normal(7)
    ab = np.column_stack([A.T @ A, A.T @ f])
    _solve4(ab)
    np.testing.assert_allclose(ab[:, 4], np.linalg.lstsq(A, f, rcond=None)[0], rtol=1e-12, atol=1e-12)
