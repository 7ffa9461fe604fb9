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


@pytest.mark.parametrize("filter_torques", [True, False])
def test_momentum_observer_torque_step_in_free_fall(model: mujoco.MjModel, filter_torques: bool) -> None:
    """The robot falling freely (no contact; the simulator's state as the sample), a 100 N m step of
    the left knee command at 125 ms: with ``observer_filter_torques`` the step's acceleration and the
    command pass the stages together and the left foot's load stays below 0.03 m g over the next
    3 ms (measured 3 N; 6.5 N at most before the step, the fall's start); with the torques entering
    unfiltered (the default) the step reads at once as a foot load (measured 107 N, above the 0.2 m g
    touchdown threshold: a touchdown in the air), the mechanism of the detector's touchdowns before
    contact where the controller switched domains early (docs/estimation.md). (Both then drift alike
    to about 40 N within 12 ms: the leg's fast swing against the soft loops, a model error common to
    both.)"""
    from hlip.robots.cassie.contact_momentum import MomentumContactDetector

    d = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, d, model.key(cst.KEYFRAME_HOME).id)
    d.qpos[2] += 5.0  # far above the floor: no contact
    mujoco.mj_forward(model, d)
    chain = ClosedChainSolver(model, compliant=True)
    cfg = ContactConfig(observer_filter_torques=filter_torques)
    det = MomentumContactDetector(model, cfg, chain, in_contact=False)
    knee = cst.ACTUATORS.index(cst.joint("left", "knee"))
    gear = model.actuator_gear[:, 0]
    tau = np.zeros(model.nu)
    loads = []
    flags = []
    for k in range(257):
        if k == 250:
            tau[knee] = 100.0
        sol = chain.solve(d.qpos[chain.meas_qadr], d.qvel[chain.meas_dof])
        det.update(sol.q_joints_rad, sol.qd_joints_rad_s, d.qpos[3:7], d.qvel[0:3], d.qvel[3:6], tau)
        loads.append(det.load_n[0])
        flags.append(bool(det.contact[0]))
        d.ctrl[:] = tau / gear  # the sample, then the command of the step that starts at it
        mujoco.mj_step(model, d)
        assert d.ncon == 0
    load = np.abs(np.array(loads))
    small = 0.03 * det.force_on / cfg.force_on_weight  # 0.03 m g = 9.8 N
    assert load[20:250].max() < small, load[20:250].max()
    assert not any(flags[:250])
    if filter_torques:
        assert load[250:].max() < small, load[250:]
        assert not any(flags)
    else:
        assert load[251] > det.force_on, load[250:]
        assert flags[-1]
