"""The controller's touchdown (CassieController._touchdown) reads the observation's contact estimate,
and the truth backend's estimate is MuJoCo's foot contacts (no ground height in either)."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.sim.backend import MujocoBackend


def test_backend_contact_is_mujocos_foot_contacts() -> None:
    """Standing on the floor after a step both feet touch it; the robot lifted 5 cm touches nothing."""
    m = load_model()
    b = MujocoBackend(m)
    b.reset()
    obs = b.step(np.zeros(m.nu))
    assert obs.foot_contact is not None and obs.foot_contact.tolist() == [True, True]
    b.data.qpos[2] += 0.05
    mujoco.mj_forward(m, b.data)
    assert b.observe().foot_contact.tolist() == [False, False]  # type: ignore[union-attr]


def test_touchdown_follows_the_contact_estimate_whatever_the_foot_height() -> None:
    """With a contact estimate the switch is the swing foot's entry, per side (the feet level or not);
    without one (a hand-built sample) the flat-ground rule: level feet read as a touchdown."""
    m = load_model()
    b = MujocoBackend(m)
    obs = b.reset()
    ctl = CassieController(m, ControllerConfig())
    s = ctl.kin.update(obs)
    for left, right in ((True, False), (False, True), (False, False)):
        o = dataclasses.replace(obs, foot_contact=np.array([left, right]))
        assert ctl._touchdown(o, s, "left") is left
        assert ctl._touchdown(o, s, "right") is right
    flat = dataclasses.replace(obs, foot_contact=None)
    assert ctl._touchdown(flat, s, "left") and ctl._touchdown(flat, s, "right")  # feet level
