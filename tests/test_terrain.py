"""The terrain surface f_terr(x, y) of Eq. (15): heights and gradients against closed
forms and finite differences, and the pieces the planner keeps footholds on."""

import numpy as np
import pytest

from drake_locomotion.scenario import Terrain
from drake_locomotion.terrain import TerrainModel

RNG = np.random.default_rng(7)
XY = RNG.uniform(-2.0, 3.0, size=(50, 2))


def test_flat():
    model = TerrainModel(Terrain(kind="flat", height=0.12))
    np.testing.assert_allclose(model.height(XY[:, 0], XY[:, 1]), np.full(len(XY), 0.12))
    np.testing.assert_allclose(model.gradient(XY[:, 0], XY[:, 1]), np.zeros((len(XY), 2)))
    np.testing.assert_allclose(model.height(0.3, -0.4), 0.12)
    np.testing.assert_allclose(model.normal(0.3, -0.4), [0.0, 0.0, 1.0])
    assert model.is_affine


@pytest.mark.parametrize("angle_deg, direction_deg", [(10.0, 0.0), (15.0, 30.0), (8.0, -120.0)])
def test_slope_closed_form(angle_deg, direction_deg):
    h0 = 0.05
    model = TerrainModel(
        Terrain(
            kind="slope", height=h0, slope_angle_deg=angle_deg, slope_direction_deg=direction_deg
        )
    )
    tan = np.tan(np.radians(angle_deg))
    psi = np.radians(direction_deg)
    x, y = XY[:, 0], XY[:, 1]
    # The plane through (0, 0, h0) rising at tan(angle) along (cos ψ, sin ψ).
    np.testing.assert_allclose(
        model.height(x, y), h0 + tan * (x * np.cos(psi) + y * np.sin(psi)), rtol=1e-12, atol=1e-12
    )
    np.testing.assert_allclose(
        model.gradient(x, y),
        np.tile([tan * np.cos(psi), tan * np.sin(psi)], (len(x), 1)),
        rtol=1e-12,
    )
    # One metre along the rising direction climbs tan(angle); across it stays level.
    np.testing.assert_allclose(model.height(np.cos(psi), np.sin(psi)) - h0, tan, rtol=1e-12)
    np.testing.assert_allclose(model.height(-np.sin(psi), np.cos(psi)) - h0, 0.0, atol=1e-12)
    # The normal tilts by the slope angle.
    n = model.normal(0.2, 0.1)
    np.testing.assert_allclose(np.degrees(np.arccos(n[2])), angle_deg, rtol=1e-10)
    piece = model.foothold_region(0.3, 0.4)
    np.testing.assert_allclose(
        [piece.z0, piece.gx, piece.gy], [h0, tan * np.cos(psi), tan * np.sin(psi)]
    )
    assert np.isinf(piece.x_min) and np.isinf(piece.x_max)


STEP = Terrain(kind="step", height=0.02, step_height=0.23, step_x=1.0, step_edge_margin=0.05)


def test_step_both_sides():
    model = TerrainModel(STEP)
    low_x = np.array([-1.0, 0.0, 0.5, 0.99])
    high_x = np.array([1.01, 1.5, 3.0])
    y = 0.3
    np.testing.assert_allclose(model.height(low_x, y), np.full(4, 0.02))
    np.testing.assert_allclose(model.height(high_x, y), np.full(3, 0.25))
    # Each flat side has zero gradient.
    np.testing.assert_allclose(model.gradient(low_x, y), np.zeros((4, 2)))
    np.testing.assert_allclose(model.gradient(high_x, y), np.zeros((3, 2)))
    # Heights do not depend on y.
    np.testing.assert_allclose(model.height(np.full(5, 1.5), XY[:5, 1]), np.full(5, 0.25))
    assert not model.is_affine


def test_step_foothold_region():
    model = TerrainModel(STEP)
    low = model.foothold_region(0.6, 0.0)
    np.testing.assert_allclose([low.z0, low.gx, low.gy], [0.02, 0.0, 0.0])
    np.testing.assert_allclose(low.x_max, 1.0 - 0.05)
    assert low.x_min == -np.inf
    high = model.foothold_region(1.3, 0.0)
    np.testing.assert_allclose([high.z0, high.gx, high.gy], [0.25, 0.0, 0.0])
    np.testing.assert_allclose(high.x_min, 1.0 + 0.05)
    assert high.x_max == np.inf
    # Each piece agrees with the surface on its own side, away from the edge.
    for piece, x in ((low, 0.9), (high, 1.1)):
        np.testing.assert_allclose(piece.z0 + piece.gx * x + piece.gy * 0.2, model.height(x, 0.2))


# A 3 x 4 grid: heights[i][j] at (origin_x + i h, origin_y + j h).
MAP_ORIGIN = [-0.5, 0.2]
MAP_SPACING = 0.25
MAP_HEIGHTS = [
    [0.00, 0.05, 0.02, 0.10],
    [0.03, 0.08, 0.12, 0.04],
    [0.07, 0.01, 0.09, 0.06],
]


def _height_map():
    return TerrainModel(
        Terrain(
            kind="height_map",
            map_origin=MAP_ORIGIN,
            map_spacing=MAP_SPACING,
            map_heights=MAP_HEIGHTS,
        )
    )


def test_height_map_at_grid_corners():
    model = _height_map()
    grid = np.array(MAP_HEIGHTS)
    for i in range(grid.shape[0]):
        for j in range(grid.shape[1]):
            x = MAP_ORIGIN[0] + i * MAP_SPACING
            y = MAP_ORIGIN[1] + j * MAP_SPACING
            np.testing.assert_allclose(
                model.height(x, y), grid[i, j], atol=1e-12, err_msg=f"node {i},{j}"
            )


def test_height_map_at_cell_centres():
    model = _height_map()
    grid = np.array(MAP_HEIGHTS)
    for i in range(grid.shape[0] - 1):
        for j in range(grid.shape[1] - 1):
            x = MAP_ORIGIN[0] + (i + 0.5) * MAP_SPACING
            y = MAP_ORIGIN[1] + (j + 0.5) * MAP_SPACING
            # Bilinear at the centre: the mean of the four corners.
            corners = grid[i : i + 2, j : j + 2].mean()
            np.testing.assert_allclose(
                model.height(x, y), corners, rtol=1e-12, err_msg=f"cell {i},{j}"
            )
            # Midpoint of an edge: the mean of its two nodes.
            np.testing.assert_allclose(
                model.height(x, MAP_ORIGIN[1] + j * MAP_SPACING),
                grid[i : i + 2, j].mean(),
                rtol=1e-12,
            )


def test_height_map_smoothstep_bilinear_by_hand():
    model = _height_map()
    grid = np.array(MAP_HEIGHTS)
    # Cell (1, 2) at fractions (0.3, 0.8), weights through s(u) = 3u² - 2u³.
    u, w = 0.3, 0.8
    fu, fw = 3 * u**2 - 2 * u**3, 3 * w**2 - 2 * w**3
    x = MAP_ORIGIN[0] + (1 + u) * MAP_SPACING
    y = MAP_ORIGIN[1] + (2 + w) * MAP_SPACING
    expected = (
        grid[1, 2] * (1 - fu) * (1 - fw)
        + grid[2, 2] * fu * (1 - fw)
        + grid[1, 3] * (1 - fu) * fw
        + grid[2, 3] * fu * fw
    )
    np.testing.assert_allclose(model.height(x, y), expected, rtol=1e-12)


def test_height_map_gradient_vs_central_differences():
    model = _height_map()
    rng = np.random.default_rng(11)
    nx, ny = np.array(MAP_HEIGHTS).shape
    # Points well inside cells (fractions in [0.1, 0.9]) so that ±h stays in one cell.
    i = rng.integers(0, nx - 1, size=40)
    j = rng.integers(0, ny - 1, size=40)
    fu, fw = rng.uniform(0.1, 0.9, size=(2, 40))
    x = MAP_ORIGIN[0] + (i + fu) * MAP_SPACING
    y = MAP_ORIGIN[1] + (j + fw) * MAP_SPACING
    h = 1e-6
    fd = np.stack(
        [
            (model.height(x + h, y) - model.height(x - h, y)) / (2 * h),
            (model.height(x, y + h) - model.height(x, y - h)) / (2 * h),
        ],
        axis=-1,
    )
    np.testing.assert_allclose(model.gradient(x, y), fd, rtol=1e-6, atol=1e-8)


def test_height_map_gradient_is_continuous_across_cell_edges():
    model = _height_map()
    # Just left and right of the grid line x = origin + 2 spacing, inside the grid.
    y = MAP_ORIGIN[1] + 1.3 * MAP_SPACING
    x = MAP_ORIGIN[0] + 2 * MAP_SPACING
    left = model.gradient(x - 1e-7, y)
    right = model.gradient(x + 1e-7, y)
    np.testing.assert_allclose(left, right, atol=1e-5)


def test_height_map_is_clamped_outside_the_grid():
    model = _height_map()
    grid = np.array(MAP_HEIGHTS)
    y = MAP_ORIGIN[1] + 1.5 * MAP_SPACING
    # Left of the grid: the first row's profile; gradient along x vanishes there.
    np.testing.assert_allclose(
        model.height(MAP_ORIGIN[0] - 1.0, y), grid[0, 1:3].mean(), rtol=1e-12
    )
    np.testing.assert_allclose(model.gradient(MAP_ORIGIN[0] - 1.0, y)[0], 0.0, atol=1e-15)
    with pytest.raises(ValueError):
        model.foothold_region(0.0, 0.0)


def test_support_line_rises_and_normals_from_the_pieces():
    """The 3-D support line of each step (Eq. 13) rises with the terrain under its two
    feet: tan(angle) times the line's run along the slope, the step height for a pair
    straddling a step's edge; the normal under a pair on the slope tilts by the angle."""
    from pathlib import Path

    from drake_locomotion.planning.constraints import (
        constant_rises,
        pair_pieces,
        support_line_rises,
        support_normals,
    )
    from drake_locomotion.planning.problem import long_term_spec
    from drake_locomotion.scenario import load_scenario

    scenarios = Path(__file__).resolve().parents[1] / "scenarios"
    spec = long_term_spec(load_scenario(scenarios / "jump_slope.yaml"))
    lines = spec.support_lines
    tan = np.tan(np.radians(5.0))
    np.testing.assert_allclose(constant_rises(spec), tan * lines[:, 0], rtol=1e-12)
    np.testing.assert_allclose(
        support_line_rises(spec, spec.guess_footholds), tan * lines[:, 0], rtol=1e-9
    )
    tilt = np.degrees(np.arccos(support_normals(spec)[:, 2]))
    np.testing.assert_allclose(tilt, 5.0, rtol=1e-9)

    spec = long_term_spec(load_scenario(scenarios / "step_transition.yaml"))
    rises = np.array(constant_rises(spec))
    heights = np.array([[a.z0, b.z0] for a, b in pair_pieces(spec)])
    np.testing.assert_allclose(rises, heights[:, 0] - heights[:, 1], atol=1e-12)
    straddling = heights[:, 0] != heights[:, 1]
    assert straddling.any() and not straddling.all()
    np.testing.assert_allclose(np.abs(rises[straddling]), 0.23, rtol=1e-12)
    np.testing.assert_allclose(rises[~straddling], 0.0, atol=1e-12)
    np.testing.assert_allclose(
        support_normals(spec), np.tile([0.0, 0.0, 1.0], (len(rises), 1)), atol=1e-12
    )
