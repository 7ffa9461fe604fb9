"""Uneven-ground worlds: the Menagerie Cassie scene with boxes added to the scene (never to the robot).

The scene spec comes from ``mujoco_menagerie`` (``Robot.spec()``: robot, floor, light), the robot model
inside it is untouched. :func:`uneven_ground_model` lowers the floor by ``max_step_m`` and paves the
walking area with boxes whose top heights are drawn uniformly in ``[-max_step_m, +max_step_m]``
(seeded), except a flat start pad at height 0 under the robot's keyframe.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from hlip.errors import InvalidParameter
from hlip.robots.cassie import spec as cst

__all__ = ["TerrainConfig", "uneven_ground_model"]


@dataclass(frozen=True)
class TerrainConfig:
    """Stepping-stone terrain.

    Attributes:
        max_step_m: Largest height of a tile above or below the start pad [m].
        tile_length_m: Tile size along x [m]; tiles span ``width_m`` along y.
        x_start_m, x_end_m: Extent of the tiles along x [m]; the start pad covers x < x_start_m.
        width_m: Extent along y (centred) [m].
        seed: Seed of the tile heights.
    """

    max_step_m: float = 0.05
    tile_length_m: float = 0.2
    x_start_m: float = 0.15
    x_end_m: float = 4.0
    width_m: float = 1.2
    seed: int = 0

    def __post_init__(self) -> None:
        if not (0 < self.max_step_m <= 0.2):
            raise InvalidParameter("max_step_m", self.max_step_m, "in (0, 0.2] m")
        if not (self.tile_length_m > 0 and self.x_end_m > self.x_start_m and self.width_m > 0):
            raise InvalidParameter("tile_length_m", self.tile_length_m, "> 0 with x_end_m > x_start_m")


def uneven_ground_model(config: TerrainConfig = TerrainConfig()) -> tuple[mujoco.MjModel, list[float]]:
    """Compile the Cassie scene with the terrain; returns the model and the tile top heights [m]."""
    import mujoco_menagerie

    spec = mujoco_menagerie.get(cst.MENAGERIE_NAME).spec()
    h = config.max_step_m
    floor = next(g for g in spec.geoms if g.name == cst.FLOOR_GEOM)
    floor.pos = [0.0, 0.0, -h]
    rng = np.random.default_rng(config.seed)
    n = math.ceil((config.x_end_m - config.x_start_m) / config.tile_length_m)
    tops = [float(v) for v in rng.uniform(-h, h, n)]
    world = spec.worldbody
    rgba_lo, rgba_hi = np.array([0.25, 0.35, 0.45, 1.0]), np.array([0.75, 0.7, 0.55, 1.0])

    def box(name: str, x0: float, x1: float, top: float) -> None:
        g = world.add_geom()
        g.name = name
        g.type = mujoco.mjtGeom.mjGEOM_BOX
        g.size = [0.5 * (x1 - x0), 0.5 * config.width_m, 0.5 * (top + h)]
        g.pos = [0.5 * (x0 + x1), 0.0, 0.5 * (top - h)]
        g.conaffinity = floor.conaffinity
        g.condim = floor.condim
        w = (top + h) / (2 * h)
        g.rgba = list((1 - w) * rgba_lo + w * rgba_hi)

    box("terrain-start", -1.0, config.x_start_m, 0.0)
    for i, top in enumerate(tops):
        x0 = config.x_start_m + i * config.tile_length_m
        box(f"terrain-tile-{i}", x0, x0 + config.tile_length_m, top)
    return spec.compile(), tops
