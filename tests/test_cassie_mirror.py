"""Mirror symmetry (issue 9, item 4; docs/cassie.md, *Mirror symmetry*): the Menagerie Cassie's
left/right asymmetries are the measured few, and on a symmetrised copy of the model the controller
walks a command and its mirror (vy -> -vy, started on the mirrored leg from a mirrored state) as
mirror images of each other."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hlip.experiments.mirror import mirror_map, model_asymmetries, run_pair, symmetrised_model
from hlip.orbits import Stance
from hlip.robots.cassie.command import command_start_s, ramped_command
from hlip.robots.cassie.model import load_model
from hlip.sim.walk import WalkConfig

# (what, body / joint / geom) -> measured size [m, kg m^2 or rad]: everything else of the model
# (masses, joint anchors and axes, ranges, springs, damping, armature, gears, ctrl ranges, the loop
# anchors at qpos0, the IMU site, the foot capsules) is the exact mirror image (<= 1e-9)
MEASURED = {
    ("body COM", "cassie-pelvis"): 6.92e-4,  # y = -0.346 mm
    ("body world inertia", "cassie-pelvis"): 8.28e-4,  # Iyz 4.14e-4, Ixy -1.28e-5 kg m^2
    ("body COM", "left-hip-roll"): 2.0e-4,  # y -0.1351 vs -0.1349 m
    ("geom position", "left-tarsus#1"): 9.2e-4,  # the leg-leg collision capsules
    ("geom position", "left-tarsus#2"): 9.2e-4,
    ("geom position", "cassie-pelvis#0"): 9.2e-5,  # the visual mesh
}


def _key(row: dict) -> tuple[str, str]:
    return (row["what"].split(": ", 1)[-1], row["name"])


def test_model_asymmetries_are_the_measured_ones() -> None:
    """The model's asymmetries at qpos0 are the pelvis COM / inertia, the left hip-roll COM and the
    tarsus collision capsules, of the measured sizes (+-2 %); the keyframe ``home`` adds only its
    left heel spring (2.26e-6 rad) and the sub-micrometre loop residuals that follow from it."""
    rows = model_asymmetries(load_model())
    at_zero = {_key(r): r["size"] for r in rows if not r["what"].startswith("home")}
    assert set(at_zero) == set(MEASURED), sorted(at_zero)
    for k, size in MEASURED.items():
        assert at_zero[k] == pytest.approx(size, rel=0.02), (k, at_zero[k])
    home = [r for r in rows if r["what"].startswith("home") and _key(r) not in MEASURED]
    heel = [r for r in home if r["what"] == "home: joint position (signed)"]
    assert [r["name"] for r in heel] == ["left-heel-spring"] and heel[0]["size"] == pytest.approx(
        2.259e-6, rel=1e-3
    )
    assert max(r["size"] for r in home if r not in heel) < 1e-6


def test_joint_mirror_signs_and_the_symmetrised_copy() -> None:
    """Hip roll and yaw change sign under the mirror, every other hinge keeps it; the symmetrised
    copy keeps only the keyframe's and the visual mesh's asymmetries, and the shipped model is left
    as it was."""
    m = load_model()
    mm = mirror_map(m)
    sign = dict(zip(mm.hinge_names, mm.hinge_sign.tolist(), strict=True))
    assert {n for n, s in sign.items() if s < 0} == {
        f"{s}-hip-{j}" for s in ("left", "right") for j in ("roll", "yaw")
    }
    ipos = m.body_ipos.copy()
    rows = model_asymmetries(symmetrised_model(m))
    assert {_key(r) for r in rows if not r["what"].startswith("home")} == {
        ("geom position", "cassie-pelvis#0")
    }
    assert np.array_equal(m.body_ipos, ipos)


@pytest.mark.slow
def test_controller_walks_a_command_and_its_mirror_as_mirror_images() -> None:
    """sP1-cP1 at (0, +0.3) and (0, -0.3), 5 s (1.5 s of the command), the mirror started on the
    right leg, both from the mirror-symmetric home on the symmetrised model: every body's world
    position stays within 1e-4 m of the mirror image's (measured: 8e-6 m over 10 s; on the shipped
    model the same protocol drifts by 0.6-3 cm, and started on the same leg by 5-44 cm)."""
    cfg = dataclasses.replace(WalkConfig(sagittal="p1", coronal="p1", velocity=(0.0, 0.3)), duration=5.0)
    out = run_pair(cfg, b_first="right", mirror_start=True, symmetric_model=True)
    assert out["fell"] == [None, None] and out["stance_first_differs"] is None
    assert max(out["body_position_diff_m_per_s"]) < 1e-4, out["body_position_diff_m_per_s"]
    assert out["first_over_0.01"] is None, out["first_over_0.01"]


def test_command_start_rule() -> None:
    """``command_phase``: "any" starts the ramp at command_time; "swing-out" / "swing-in" at the
    lift-off before the first one (at or after command_time) whose swing leg is on the commanded
    side / the other side, so that the first nonzero step swings that leg; mirrored for vy < 0; a
    forward command is not delayed; None until the lift-off has come."""
    L, R = Stance.LEFT, Stance.RIGHT
    lifts = [(1.0 + 0.4 * k, L if k % 2 == 0 else R) for k in range(9)]  # 1.0 L, 1.4 R, ..., 4.2 L
    assert command_start_s((0.0, 0.3), 3.5, "any", 0.4, ()) == 3.5
    assert command_start_s((0.3, 0.0), 3.5, "swing-out", 0.4, ()) == 3.5
    assert command_start_s((0.0, 0.3), 3.5, "swing-out", 0.4, lifts) == pytest.approx(
        3.4
    )  # 3.8 R: left swings
    assert command_start_s((0.0, -0.3), 3.5, "swing-in", 0.4, lifts) == pytest.approx(3.4)
    assert command_start_s((0.0, 0.3), 3.5, "swing-in", 0.4, lifts) == pytest.approx(3.8)  # 4.2 L
    assert command_start_s((0.0, 0.3), 3.5, "swing-in", 0.4, lifts[:8]) is None
    assert command_start_s((0.0, 0.3), 1.0, "swing-in", 0.4, lifts[:1]) == pytest.approx(0.6)
    v = (0.1, 0.3)
    assert ramped_command(v, 1.0, None, 9.0) == (0.0, 0.0) and ramped_command(v, 1.0, 3.4, 3.3) == (0.0, 0.0)
    assert ramped_command(v, 1.0, 3.4, 3.4) == (0.0, 0.0) and ramped_command(v, 1.0, 3.4, 4.5) == v
    assert 0.0 < ramped_command(v, 1.0, 3.4, 3.8)[1] < 0.3 and ramped_command(v, 0.0, 3.4, 3.4) == v


def _within(v: float, target: float) -> bool:
    return abs(v - target) <= max(0.05, 0.15 * abs(target))


@pytest.mark.slow
def test_lateral_command_at_0_3_and_its_mirror_walk_alike() -> None:
    """sP2-cP1 at (0, +0.3) and (0, -0.3) with the defaults (first_stance="command-side"): both walk
    within tolerance, mirrored within 0.03 m/s per axis on the last 2 s and 4 s (measured 0.001 /
    0.009 and 0.001 / 0.003 m/s; with the left leg first for both, as before the rule, vx 0.048 and
    vy 0.049 apart)."""
    from hlip.sim.walk import run_walk

    logs = [run_walk(WalkConfig(sagittal="p2", coronal="p1", velocity=(0.0, vy))) for vy in (0.3, -0.3)]
    assert not any(log.fell() for log in logs)
    for window in (2.0, 4.0):
        (ax, ay), (bx, by) = (log.final_velocity(window) for log in logs)
        assert _within(ax, 0.0) and _within(ay, 0.3) and _within(bx, 0.0) and _within(by, -0.3), (
            window,
            ay,
            by,
        )
        assert abs(ax - bx) <= 0.03 and abs(ay + by) <= 0.03, (window, (ax, ay), (bx, by))
