"""The terrain surface f_terr(x, y) of Eq. (15): height and gradient, and how the
planner keeps a foothold on it.

One interface for every kind: `height(x, y)` and `gradient(x, y)` work on scalars and
numpy arrays. The planner asks `foothold_region(x, y)` which smooth piece a foothold is
on: flat and slope are one affine piece; a step is two flat pieces separated by the edge,
and the planner assigns each foothold to one of them from the initial guess (a linear
region constraint keeps it `step_edge_margin` away from the edge), so that the program
never sees the discontinuity; a height map interpolates its grid with smoothstep-bilinear weights
(the cell fractions u pass through s(u) = 3u² - 2u³), which meets every grid value, is
continuously differentiable across cell edges, and so is a smooth nonlinear equality for
Newton-type solvers (plain bilinear interpolation has a gradient that jumps at every
edge, and SQP iterations chatter there).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from drake_locomotion.scenario import Terrain


@dataclass(frozen=True)
class AffinePiece:
    """z = z0 + gx x + gy y on the half-planes bounds (x_min <= x <= x_max)."""

    z0: float
    gx: float
    gy: float
    x_min: float = -np.inf
    x_max: float = np.inf


class TerrainModel:
    """Height and gradient of the scenario's terrain."""

    def __init__(self, terrain: Terrain):
        self.config = terrain
        self.kind = terrain.kind
        if terrain.kind == "slope":
            tan = np.tan(np.radians(terrain.slope_angle_deg))
            psi = np.radians(terrain.slope_direction_deg)
            self._g = (tan * np.cos(psi), tan * np.sin(psi))
        else:
            self._g = (0.0, 0.0)
        if terrain.kind == "height_map":
            self._grid = np.asarray(terrain.map_heights, dtype=float)
            self._origin = np.asarray(terrain.map_origin, dtype=float)
            self._h = float(terrain.map_spacing)

    # -- height map helpers -------------------------------------------------------
    def _cell(self, x, y):
        nx, ny = self._grid.shape
        u = (np.asarray(x, dtype=float) - self._origin[0]) / self._h
        w = (np.asarray(y, dtype=float) - self._origin[1]) / self._h
        u = np.clip(u, 0.0, nx - 1.0)
        w = np.clip(w, 0.0, ny - 1.0)
        i = np.minimum(np.floor(u).astype(int), nx - 2)
        j = np.minimum(np.floor(w).astype(int), ny - 2)
        return i, j, u - i, w - j

    @staticmethod
    def _smoothstep(f):
        return f * f * (3 - 2 * f), 6 * f * (1 - f)

    def height(self, x, y):
        """f_terr(x, y) [m]."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        t = self.config
        if self.kind in ("flat", "slope"):
            return t.height + self._g[0] * x + self._g[1] * y
        if self.kind == "step":
            return t.height + np.where(x > t.step_x, t.step_height, 0.0) + 0 * y
        i, j, fu, fw = self._cell(x, y)
        fu, _ = self._smoothstep(fu)
        fw, _ = self._smoothstep(fw)
        g = self._grid
        return (
            g[i, j] * (1 - fu) * (1 - fw)
            + g[i + 1, j] * fu * (1 - fw)
            + g[i, j + 1] * (1 - fu) * fw
            + g[i + 1, j + 1] * fu * fw
        )

    def scalar_height(self) -> Callable[[float, float], float]:
        """f_terr(x, y) [m] for one scalar point, as a float: `height`'s numbers to the bit
        (the same float64 operations in the same order) without numpy's cost on scalars,
        for callers that ask many times per step (the whole-body controller at 1 kHz).
        A height map goes through `height`."""
        t = self.config
        z0 = t.height
        if self.kind in ("flat", "slope"):
            gx, gy = (float(g) for g in self._g)
            return lambda x, y: z0 + gx * x + gy * y
        if self.kind == "step":
            edge, rise = t.step_x, t.step_height
            return lambda x, y: z0 + (rise if x > edge else 0.0) + 0 * y
        return lambda x, y: float(self.height(x, y))

    def constant_normal(self) -> np.ndarray | None:
        """The unit normal (3) where it is the same everywhere (flat, slope, step: its two
        levels and the edge, where `gradient` is zero), as `normal` gives it; None for a
        height map."""
        if self.kind not in ("flat", "slope", "step"):
            return None
        return self.normal(np.zeros(1), np.zeros(1))[0]

    def gradient(self, x, y):
        """(∂f/∂x, ∂f/∂y) [-]; zero on a step's flat pieces, undefined on its edge; zero
        across the grid lines of a height map (smoothstep weights)."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        if self.kind in ("flat", "slope", "step"):
            zeros = np.zeros(np.broadcast(x, y).shape)
            return np.stack([zeros + self._g[0], zeros + self._g[1]], axis=-1)
        i, j, fu, fw = self._cell(x, y)
        fu, du = self._smoothstep(fu)
        fw, dw = self._smoothstep(fw)
        g = self._grid
        dfu = du * ((g[i + 1, j] - g[i, j]) * (1 - fw) + (g[i + 1, j + 1] - g[i, j + 1]) * fw)
        dfw = dw * ((g[i, j + 1] - g[i, j]) * (1 - fu) + (g[i + 1, j + 1] - g[i + 1, j]) * fu)
        nx, ny = g.shape
        u = (x - self._origin[0]) / self._h
        w = (y - self._origin[1]) / self._h
        dfu = np.where((u < 0) | (u > nx - 1), 0.0, dfu)
        dfw = np.where((w < 0) | (w > ny - 1), 0.0, dfw)
        return np.stack([dfu / self._h, dfw / self._h], axis=-1)

    def normal(self, x, y) -> np.ndarray:
        """Unit surface normal at (x, y)."""
        gx, gy = np.moveaxis(self.gradient(x, y), -1, 0)
        n = np.stack([-gx, -gy, np.ones_like(gx)], axis=-1)
        return n / np.linalg.norm(n, axis=-1, keepdims=True)

    @property
    def is_affine(self) -> bool:
        return self.kind in ("flat", "slope")

    def foothold_region(self, x: float, y: float) -> AffinePiece:
        """The smooth piece that the planner keeps a foothold guessed at (x, y) on.

        Only for flat, slope and step terrain (a height map is handled as one smooth
        nonlinear surface)."""
        t = self.config
        if self.kind in ("flat", "slope"):
            return AffinePiece(t.height, self._g[0], self._g[1])
        if self.kind == "step":
            if x > t.step_x:
                return AffinePiece(
                    t.height + t.step_height, 0.0, 0.0, x_min=t.step_x + t.step_edge_margin
                )
            return AffinePiece(t.height, 0.0, 0.0, x_max=t.step_x - t.step_edge_margin)
        raise ValueError("a height map has no affine pieces")
