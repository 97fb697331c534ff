"""The controller's per-tick terrain queries (`TerrainModel.scalar_height`,
`constant_normal`) give
`TerrainModel`'s numbers to the bit: the height of one point as a float, and the
constant normal of flat, sloped and stepped ground (a height map has none)."""

from __future__ import annotations

import numpy as np
import pytest

from drake_locomotion.scenario import Terrain
from drake_locomotion.terrain import TerrainModel

TERRAINS = {
    "flat": Terrain(height=0.05),
    "slope": Terrain(kind="slope", height=0.1, slope_angle_deg=12.0, slope_direction_deg=30.0),
    "step": Terrain(kind="step", height=-0.02, step_height=0.23, step_x=1.2),
    "height_map": Terrain(
        kind="height_map", map_spacing=0.5, map_heights=[[0.0, 0.1, 0.0], [0.2, 0.05, 0.3]]
    ),
}


def _points(n: int = 400) -> np.ndarray:
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.0, 3.0, size=(n, 2))
    points[:4, 0] = (1.2, np.nextafter(1.2, 2.0), np.nextafter(1.2, 0.0), -0.0)  # the edge
    return points


@pytest.mark.parametrize("kind", list(TERRAINS))
def test_height_function_is_the_models_height_to_the_bit(kind):
    model = TerrainModel(TERRAINS[kind])
    height = model.scalar_height()
    for x, y in _points().tolist():
        expected = float(model.height(x, y))
        assert height(x, y) == expected
        assert height(np.float64(x), np.float64(y)) == expected


@pytest.mark.parametrize("kind", ["flat", "slope", "step"])
def test_constant_normal_is_the_models_normal_to_the_bit(kind):
    model = TerrainModel(TERRAINS[kind])
    normal = model.constant_normal()
    points = _points()
    for chunk in (points[:4], points[4:6], points[6:7], points[7:]):
        rows = model.normal(chunk[:, 0], chunk[:, 1])
        tiled = np.tile(normal, (len(chunk), 1))
        assert np.array_equal(rows, tiled)
        assert np.array_equal(np.signbit(rows), np.signbit(tiled))
    assert np.isclose(np.linalg.norm(normal), 1.0)


def test_a_height_map_has_no_constant_normal():
    assert TerrainModel(TERRAINS["height_map"]).constant_normal() is None
