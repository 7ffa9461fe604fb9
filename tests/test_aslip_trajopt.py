"""Stepping-in-place collocation: solved once per module; periodicity, constraints, re-simulation."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hlip.aslip.model import ASLIPParams, ConstantLegSpring
from hlip.aslip.trajopt import (
    TrajOptConfig,
    default_gait_path,
    load_gait,
    optimize_stepping_in_place,
    swap_legs,
)
from hlip.aslip.walking import get_gait, resimulate_gait
from hlip.errors import InvalidParameter
from hlip.robots.cassie.leg_spring import cassie_aslip_params

TOL = 1e-6


@pytest.fixture(scope="module")
def solved():
    params = cassie_aslip_params()
    return params, optimize_stepping_in_place(params)


def test_solves_fast_from_the_crude_guess(solved):
    _, res = solved
    assert res.success and res.status == "Solve_Succeeded"
    assert res.solve_time_s < 10.0
    assert 0 < res.iterations < 200
    assert res.max_constraint_violation < 1e-6
    assert res.cost > 0


def test_periodic_with_leg_relabeling_and_zero_velocity(solved):
    _, res = solved
    g = res.gait
    assert np.max(np.abs(g.ssp.X[:, 0] - swap_legs(g.dsp.X[:, -1]))) < TOL
    assert np.max(np.abs(g.dsp.X[:, 0] - g.ssp.X[:, -1])) < TOL  # identity impact map on X
    assert abs(g.dsp.X[0, -1] - g.ssp.X[0, 0]) < TOL  # the mass ends where it started


def test_domain_and_force_constraints(solved):
    params, res = solved
    g, C = res.gait, TrajOptConfig()
    assert C.t_ssp_range[0] - TOL <= g.t_ssp <= C.t_ssp_range[1] + TOL
    assert C.t_dsp_range[0] - TOL <= g.t_dsp <= C.t_dsp_range[1] + TOL
    mg = params.m * params.g
    assert np.all(g.ssp.F[0] >= -TOL) and np.all(g.dsp.F >= -TOL)
    assert np.all(np.abs(g.ssp.F[0] - mg) <= C.ssp_force_band * mg + 1e-3)
    assert np.all(g.ssp.F[1] == 0.0)  # the swing leg carries no force
    assert abs(g.dsp.F[0, -1]) < 1e-3  # trailing leg unloaded at lift-off [N]
    for X in (g.ssp.X, g.dsp.X):
        assert np.all(X[[4, 6]] >= params.leg_min - TOL) and np.all(X[[4, 6]] <= params.leg_max + TOL)
    assert np.all(np.abs(g.ssp.U) <= params.max_leg_accel + TOL)
    gap = np.hypot(g.ssp.X[0], g.ssp.X[1]) - g.ssp.X[6]  # swing-foot height (foot under the mass)
    assert np.all(gap[1:-1] >= -TOL)
    assert gap[len(gap) // 2] >= C.clearance - TOL
    assert abs(gap[-1]) < TOL  # touchdown exactly at the end of the SSP
    assert C.z_mean_range[0] - TOL <= g.z0 <= C.z_mean_range[1] + TOL


def test_resimulation_defect_is_small(solved):
    params, res = solved
    d = resimulate_gait(res.gait, params, steps=10)
    assert d["fell"] == 0.0
    assert d["defect_pos"] < 1e-3 and d["defect_vel"] < 1e-2  # [m], [m/s] after one step
    assert abs(d["t_ssp_error"]) < 2e-3 and abs(d["t_dsp_error"]) < 2e-3  # [s]
    assert d["drift"] < 1e-2  # after 10 steps: the gait repeats


def test_save_load_roundtrip_and_cache(solved, tmp_path, monkeypatch):
    params, res = solved
    p = res.gait.save(tmp_path / "g.json")
    g2 = load_gait(p)
    assert np.array_equal(g2.ssp.X, res.gait.ssp.X) and g2.t_dsp == res.gait.t_dsp
    assert json.loads(p.read_text())["z0"] == pytest.approx(res.gait.z0)
    monkeypatch.setenv("HLIP_CACHE_DIR", str(tmp_path / "cache"))
    assert default_gait_path() == tmp_path / "cache" / "aslip_gait.json"
    g_a, r_a = get_gait(params)
    g_b, r_b = get_gait(params)
    assert r_a is not None and r_b is None  # the second call reuses the cache
    assert np.array_equal(g_a.ssp.U, g_b.ssp.U)
    other = ASLIPParams(spring=ConstantLegSpring(8000.0, 100.0), m=params.m)
    _, r_c = get_gait(other)
    assert r_c is not None  # another model: re-optimized, not the stale cache
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    with pytest.raises(InvalidParameter):
        load_gait(bad)


def test_config_validation():
    with pytest.raises(InvalidParameter):
        TrajOptConfig(n_ssp=1)
    with pytest.raises(InvalidParameter):
        TrajOptConfig(t_ssp_range=(0.4, 0.3))
