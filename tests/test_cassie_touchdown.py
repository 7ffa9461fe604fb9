"""The controller's touchdown (CassieController._touchdown): the observation's contact estimate where
the sample carries one (the InEKF estimator's detector, no ground height), else the flat-ground rule
(the truth estimator's samples, hand-built ones, or ``wbc.domain.touchdown_source="flat-ground"``)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hlip.config import set_dotted
from hlip.errors import InvalidParameter
from hlip.robots.cassie import load_model
from hlip.robots.cassie.controller import CassieController, ControllerConfig
from hlip.sim.backend import MujocoBackend
from hlip.wbc.config import DomainConfig


def test_touchdown_follows_the_contact_estimate_whatever_the_foot_height() -> None:
    """With a contact estimate the switch is the swing foot's entry, per side (here the feet are level,
    which the flat-ground rule reads as a touchdown of either); the backend's sample carries none and
    gets the flat-ground rule; "flat-ground" ignores an estimate."""
    m = load_model()
    b = MujocoBackend(m)
    obs = b.reset()
    assert obs.foot_contact is None  # the truth estimator passes this sample through
    ctl = CassieController(m, ControllerConfig())
    s = ctl.kin.update(obs)
    for left, right in ((True, False), (False, True), (False, False)):
        o = dataclasses.replace(obs, foot_contact=np.array([left, right]))
        assert ctl._touchdown(o, s, "left") is left
        assert ctl._touchdown(o, s, "right") is right
    assert ctl._touchdown(obs, s, "left") and ctl._touchdown(obs, s, "right")  # feet level
    flat = CassieController(m, set_dotted(ControllerConfig(), "wbc.domain.touchdown_source", "flat-ground"))
    o = dataclasses.replace(obs, foot_contact=np.array([False, False]))
    assert flat._touchdown(o, flat.kin.update(o), "left")


def test_touchdown_source_is_validated() -> None:
    with pytest.raises(InvalidParameter, match="'estimate' or 'flat-ground'"):
        DomainConfig(touchdown_source="mujoco")  # type: ignore[arg-type]
