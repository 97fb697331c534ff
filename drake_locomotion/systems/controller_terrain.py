"""The terrain as the whole-body controller asks it at every tick: f_terr(x, y) for one
point as a float, and the unit normal where it is the same everywhere. Each gives the
numbers of `TerrainModel.height` and `TerrainModel.normal` to the bit (the same float64
operations in the same order), without numpy's cost on scalars."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from drake_locomotion.terrain import TerrainModel


def height_function(terrain: TerrainModel) -> Callable[[float, float], float]:
    """f_terr(x, y) [m] of `terrain` for scalar x, y, as a float: flat and slope
    z0 + g_x x + g_y y, a step z0 + (step_height if x > step_x else 0) + 0 y, a height
    map through `TerrainModel.height`."""
    config = terrain.config
    z0 = config.height
    if terrain.kind in ("flat", "slope"):
        gx, gy = (float(g) for g in terrain._g)

        def affine(x, y):
            return z0 + gx * x + gy * y

        return affine
    if terrain.kind == "step":
        edge, rise = config.step_x, config.step_height

        def step(x, y):
            return z0 + (rise if x > edge else 0.0) + 0 * y

        return step

    def any_terrain(x, y):
        return float(terrain.height(x, y))

    return any_terrain


def constant_normal(terrain: TerrainModel) -> np.ndarray | None:
    """The unit normal (3) of a terrain whose gradient is the same everywhere (flat,
    slope, step: its two levels and the edge, where `TerrainModel.gradient` is zero),
    as `TerrainModel.normal` gives it; None for a height map."""
    if terrain.kind not in ("flat", "slope", "step"):
        return None
    return terrain.normal(np.zeros(1), np.zeros(1))[0]
