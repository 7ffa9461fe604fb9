"""Cassie Fig. 6: plotting primitives on synthetic data, H-LIP orbit pieces, quick-mode figure files."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.figure import Figure

from hlip.experiments.cassie_figures import FIGURES, gait_configs, orbit_pieces
from hlip.orbits import Stance
from hlip.planner import GaitParams, StepPlanner
from hlip.plotting.cassie_plots import (
    plot_domain_durations,
    plot_orbit,
    plot_phase_segments,
    plot_positions,
    plot_push_bars,
    plot_step_sizes,
    plot_velocities,
    style_cassie_phase_axes,
)


def test_registry_lists_the_cassie_figures() -> None:
    from hlip.experiments import figure_registry
    from hlip.experiments.cassie_push import FIGURES as PUSH

    reg = figure_registry()
    for name in ("fig6", "fig6f"):
        assert reg[name] is FIGURES[name]
    assert reg["cassie_push"] is PUSH["cassie_push"]
    assert list(reg)[-4:] == ["fig6", "fig6f", "cassie_push", "envelope"]  # paper order, the studies last


def test_plot_functions_return_their_artists() -> None:
    fig = Figure()
    ax = fig.add_subplot()
    t = np.linspace(0.0, 2.0, 50)
    segs = [(np.linspace(-0.1, 0.1, 10), np.full(10, v)) for v in (0.1, 0.2, 0.3)]
    arts: list[Any] = plot_phase_segments(ax, segs, label="robot")
    assert len(arts) == 3 and len(ax.lines) == 3
    # fading: the first step lighter than the last
    assert arts[0].get_alpha() < arts[-1].get_alpha()
    assert [a.get_label() for a in arts].count("robot") == 1
    n = len(ax.lines)
    orb: list[Any] = plot_orbit(ax, segs[:2], segs[2:])
    assert len(orb) == 3 and len(ax.lines) == n + 3
    assert orb[-1].get_linestyle() == "--"
    style_cassie_phase_axes(ax, "coronal", title="t")
    assert "y" in ax.get_xlabel() and "[m/s]" in ax.get_ylabel()

    v = np.c_[np.sin(t), np.cos(t)]
    assert len(plot_velocities(fig.add_subplot(), t, v, np.zeros_like(v))) == 4
    assert len(plot_positions(fig.add_subplot(), t, v)) == 2
    k = np.arange(5)
    dur: list[Any] = plot_domain_durations(
        fig.add_subplot(), k, 0.35 + 0 * k, 0.05 + 0 * k, nominal_ssp_s=0.35, nominal_dsp_s=0.05
    )
    assert len(dur) == 4
    np.testing.assert_allclose(dur[0].get_ydata(), 0.35)
    assert dur[0].get_color() == "#d62728" and dur[1].get_color() == "#1f77b4"  # SSP red, DSP blue
    arts = plot_step_sizes(fig.add_subplot(), k, 0.1 + 0 * k, 0.2 + 0 * k, 0.1 + 0 * k, 0.2 + 0 * k)
    assert len(arts) == 4
    results = [
        {"composition": "sP1-cP2", "direction": "forward", "max_survived_n": 100.0, "censored": False},
        {"composition": "sP1-cP2", "direction": "lateral", "max_survived_n": 400.0, "censored": True},
    ]
    bars: list[Any] = plot_push_bars(fig.add_subplot(), results, ("forward", "lateral"))
    assert [b.get_height() for b in bars] == [100.0, 400.0]
    assert bars[1].get_hatch() == "//" and not bars[0].get_hatch()


@pytest.mark.parametrize("kind", ["p1", "p2"])
def test_orbit_pieces_close_the_cycle(kind: str) -> None:
    """SSP arc -> DSP segment -> jump -> next SSP arc, with the jump of the step length."""
    gp = GaitParams()
    planner = StepPlanner(gp, kind, kind, (0.3, 0.1))
    orbit = planner.sagittal.orbit
    cont, jumps = orbit_pieces(orbit)
    assert len(cont) == 4 and len(jumps) == 2
    for k, s in enumerate((Stance.LEFT, Stance.RIGHT)):
        b = orbit.stance(s)
        arc, dsp, jump = cont[2 * k], cont[2 * k + 1], jumps[k]
        np.testing.assert_allclose([arc[0][-1], arc[1][-1]], [b.x_pre, b.v_pre], atol=1e-9)
        np.testing.assert_allclose(dsp[0][-1] - dsp[0][0], b.v_pre * gp.t_dsp_s, atol=1e-12)
        np.testing.assert_allclose(jump[0][0], dsp[0][-1], atol=1e-12)
        nxt = cont[(2 * k + 2) % 4]
        np.testing.assert_allclose([jump[0][1], jump[1][1]], [nxt[0][0], nxt[1][0]], atol=1e-12)
        np.testing.assert_allclose(jump[0][0] - jump[0][1], b.step_length, atol=1e-12)


def test_cp1_orbit_is_shifted_to_the_real_foot() -> None:
    gp = GaitParams()
    planner = StepPlanner(gp, "p1", "p1", (0.0, 0.0))
    cont, _ = orbit_pieces(planner.coronal.orbit, planner.coronal_offset_m)
    # stepping in place: the virtual-point orbit is symmetric about 0; the virtual point lies toward
    # the other foot, so about the real left foot the COM is on average offset to the right (-y),
    # about the right foot to the left (+y)
    off = gp.cp1_virtual_offset_m
    assert off > 0
    np.testing.assert_allclose(np.mean(cont[0][0]), -off, atol=1e-9)
    np.testing.assert_allclose(np.mean(cont[2][0]), off, atol=1e-9)


def test_quick_configs_are_short() -> None:
    cfgs = gait_configs(quick=True)
    assert list(cfgs) == ["gait1"]
    c = cfgs["gait1"]
    assert c.name == "sP1-cP2" and c.velocity == (0.2, 0.0) and c.duration <= 3.0
    full = gait_configs()
    assert [c.velocity for c in full.values()] == [(0.2, 0.0), (0.0, 0.2), (-0.25, -0.25), (0.25, -0.15)]
    assert [c.name for c in full.values()][:2] == ["sP1-cP2", "sP2-cP1"]  # the seed's compositions


def test_quick_fig6_and_fig6f_write_their_files(tmp_path: Path) -> None:
    paths = FIGURES["fig6"](tmp_path, quick=True)
    names = {p.name for p in paths}
    assert {
        "fig6.png",
        "fig6_timeseries.csv",
        "fig6_steps.csv",
        "fig6_phase.csv",
        "fig6_config.json",
    } <= names
    for p in paths:
        assert p.is_file() and p.stat().st_size > 0
    cfg = json.loads((tmp_path / "fig6_config.json").read_text())
    g = cfg["gaits"]["gait1"]
    assert g["composition"] == "sP1-cP2" and g["config"]["velocity"] == [0.2, 0.0]
    assert not g["fell"]
    steps = (tmp_path / "fig6_steps.csv").read_text().splitlines()
    assert len(steps) >= 4  # header + at least 3 support switches in 2 s of stepping
    log_npz = tmp_path / "logs_quick" / "gait1.npz"
    assert log_npz.is_file()
    mtime = log_npz.stat().st_mtime_ns
    # fig6f renders from the cached log (no new simulation: the log file is untouched)
    paths = FIGURES["fig6f"](tmp_path, quick=True)
    assert log_npz.stat().st_mtime_ns == mtime
    strip = tmp_path / "fig6f_gait1.png"
    assert strip in paths and strip.is_file()
    from PIL import Image

    with Image.open(strip) as im:
        assert im.size == (3 * 120, 140)
        arr = np.asarray(im.convert("RGB"))
    assert arr.reshape(-1, 3).std(axis=0).max() > 10.0  # not a blank render
    meta = json.loads((tmp_path / "fig6f.json").read_text())
    assert len(meta["gaits"]["gait1"]["times_s"]) == 3
    cam = meta["gaits"]["gait1"]["camera"]
    assert cam["azimuth"] == pytest.approx(90.0)  # side view of a walk along +x
    # fixed camera aimed at the middle of the pelvis path over the frame times
    from hlip.sim.walk import WalkLog

    log = WalkLog.load(log_npz)
    idx = np.searchsorted(log.t, meta["gaits"]["gait1"]["times_s"]).clip(0, log.t.size - 1)
    x = log.qpos[idx, 0]
    assert cam["lookat"][0] == pytest.approx(0.5 * (x.min() + x.max()), abs=1e-9)


@pytest.mark.slow
def test_cli_walk_plot_and_video(tmp_path: Path) -> None:
    """``hlip cassie walk --plot --video``: both files from a 1 s run, progress on stderr, JSON on stdout."""
    import os
    import subprocess
    import sys

    import imageio_ffmpeg

    png, mp4 = tmp_path / "w.png", tmp_path / "w.mp4"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    argv = ["cassie", "walk", "--duration", "1.0", "--json", "--plot", str(png), "--video", str(mp4)]
    r = subprocess.run(
        [sys.executable, "-m", "hlip.cli", *argv], capture_output=True, text=True, timeout=600, env=env
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert json.loads(r.stdout)["duration_s"] == pytest.approx(1.0, abs=0.01)
    assert "rendering frame" in r.stderr and "video written" in r.stderr
    assert png.stat().st_size > 10_000
    reader = imageio_ffmpeg.read_frames(str(mp4))
    meta = next(reader)
    assert meta["size"] == (640, 480)
    assert sum(1 for _ in reader) == 30  # 1 s at 30 frames/s (t = 0 ... 0.9667 s)
