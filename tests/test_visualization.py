"""Figures and Meshcat scenes of a small hand-made plan: files are written whole, are
not blank, show the paper's colours, and the Meshcat scene holds the paths drawn."""

from __future__ import annotations

import base64
import re
from pathlib import Path
from types import SimpleNamespace

import matplotlib.image
import numpy as np
import pytest
from pydrake.geometry import Meshcat

from drake_locomotion.planning.plan import Plan
from drake_locomotion.scenario import Obstacle, Scenario, Task, Terrain
from drake_locomotion.terrain import TerrainModel
from drake_locomotion.visualization.figures import plot_plan, plot_run
from drake_locomotion.visualization.meshcat_draw import (
    animate_point_mass,
    draw_environment,
    draw_plan,
    slope_box,
    write_static_html,
)

DT = 0.05  # [s]
HEIGHT = 0.54  # [m]


def make_plan() -> Plan:
    """20 intervals at 0.5 m/s and 0.54 m height over four steps; interval 10 is aerial
    (ballistic, after an upward push-off on interval 9)."""
    n = 20
    acc = np.zeros((n, 3))
    acc[9, 2] = 9.81
    acc[10, 2] = -9.81
    pos = np.zeros((n + 1, 3))
    vel = np.zeros((n + 1, 3))
    pos[0] = [0.0, 0.0, HEIGHT]
    vel[0] = [0.5, 0.0, 0.0]
    for k in range(n):
        vel[k + 1] = vel[k] + acc[k] * DT
        pos[k + 1] = pos[k] + vel[k] * DT + 0.5 * acc[k] * DT**2
    step = np.array([0] * 5 + [1] * 5 + [-1] + [2] * 5 + [3] * 4)
    feet = np.array(
        [
            [pos[2, 0], 0.03, 0.0],
            [pos[7, 0], -0.03, 0.0],
            [pos[13, 0], 0.03, 0.0],
            [pos[18, 0], -0.03, 0.0],
        ]
    )
    return Plan(
        dt=DT,
        mass=40.0,
        times=DT * np.arange(n + 1),
        com_position=pos,
        com_velocity=vel,
        com_acceleration=acc,
        footholds=feet,
        step_of_sample=step,
        headings=np.zeros(4),
        support_lines=np.zeros((4, 3)),
        supports=["diagonal"] * 4,
        gait_kinds=["flying_trot"] * 4,
        initial_foothold=np.array([0.0, 0.0, 0.0]),
        metadata={"scenario": "synthetic"},
    )


def make_scenario(terrain: Terrain | None = None) -> Scenario:
    return Scenario(
        terrain=terrain or Terrain(),
        task=Task(start=[0.0, 0.0], target=[0.5, 0.0]),
        obstacles=[
            Obstacle(kind="vertical", center=[0.3, 0.35], radius=0.1, security_radius=0.05),
            Obstacle(
                kind="horizontal",
                center=[0.6, 0.85],
                radius=0.1,
                security_radius=0.05,
                known_to_planner=False,
            ),
        ],
    )


def make_run(plan: Plan) -> SimpleNamespace:
    """A reactive run that drifts sideways under one positive and one negative push."""
    m = 30
    t = np.linspace(0.0, 1.2, m)
    pos = np.stack([0.45 * t, 0.05 * np.sin(3 * t), np.full(m, HEIGHT)], axis=1)
    vel = np.gradient(pos, t, axis=0)
    active = (t > 0.2) & (t < 0.4) | (t > 0.7) & (t < 0.8)
    sign = np.where(t < 0.5, 1.0, -1.0) * active
    return SimpleNamespace(
        times=t,
        com_position=pos,
        com_velocity=vel,
        footholds=[tuple(f) for f in plan.footholds],
        push_active=active,
        push_sign=sign,
        long_term=plan,
        replan_times=[0.6],
    )


def assert_png_figure(path: Path) -> None:
    """A whole, non-blank PNG with the CoM's red and the footholds' green in it."""
    assert path.is_file()
    assert not [p for p in path.parent.iterdir() if p.name.endswith(".tmp")]
    img = matplotlib.image.imread(path)
    assert img.ndim == 3 and img.shape[0] >= 800 and img.shape[1] >= 1000, img.shape
    rgb = img[..., :3]
    assert rgb.var() > 1e-3
    red = (rgb[..., 0] > 0.9) & (rgb[..., 1] < 0.15) & (rgb[..., 2] < 0.15)
    green = (rgb[..., 1] > 0.7) & (rgb[..., 0] < 0.4) & (rgb[..., 2] < 0.4)
    assert red.sum() > 200 and green.sum() > 50, (red.sum(), green.sum())


def test_plot_plan(tmp_path: Path) -> None:
    out = plot_plan(make_plan(), make_scenario(), tmp_path / "plan.png")
    assert out == tmp_path / "plan.png"
    assert_png_figure(out)


def test_plot_plan_on_step_terrain(tmp_path: Path) -> None:
    terrain = Terrain(kind="step", step_height=0.1, step_x=0.25)
    assert_png_figure(plot_plan(make_plan(), make_scenario(terrain), tmp_path / "step.png"))


def test_plot_run(tmp_path: Path) -> None:
    plan = make_plan()
    out = plot_run(make_run(plan), make_scenario(), tmp_path / "run.png")
    assert_png_figure(out)


def decoded_commands(html: str) -> bytes:
    """The msgpack commands that StaticHtml embeds as base64 data URLs, concatenated."""
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return b"".join(base64.b64decode(b) for b in blobs)


def test_meshcat_scene_and_html(meshcat: Meshcat, tmp_path: Path) -> None:
    plan, scenario = make_plan(), make_scenario()
    draw_environment(meshcat, scenario)
    draw_plan(meshcat, plan)
    anim = animate_point_mass(meshcat, plan)
    assert anim.frames_per_second() == pytest.approx(1.0 / DT)
    for p in (
        "environment/terrain/ground",
        "environment/obstacles/0/body",
        "environment/obstacles/1/security",
        "plan/com_path",
        "plan/legs",
        "plan/footholds/3",
        "robot/com",
        "robot/legs/0",
    ):
        assert meshcat.HasPath(p), p
    assert not meshcat.HasPath("robot/legs/10")  # the aerial knot has no leg
    out = write_static_html(meshcat, tmp_path / "scene.html")
    assert out.is_file() and out.stat().st_size > 100_000
    commands = decoded_commands(out.read_text())
    for p in (
        b"/drake/plan/com_path",
        b"/drake/plan/cop/",
        b"/drake/robot/com",
        b"/drake/environment/obstacles/1/body",
    ):
        assert p in commands, p
    assert b"set_animation" in commands


@pytest.mark.parametrize(
    "terrain",
    [
        Terrain(kind="slope", slope_angle_deg=10.0, slope_direction_deg=30.0),
        Terrain(kind="step", step_height=0.23, step_x=1.0),
        Terrain(
            kind="height_map",
            map_origin=[0.0, -0.5],
            map_spacing=0.5,
            map_heights=[[0.0, 0.1, 0.0], [0.1, 0.2, 0.1], [0.0, 0.1, 0.0]],
        ),
    ],
)
def test_draw_environment_terrains(meshcat: Meshcat, terrain: Terrain) -> None:
    draw_environment(meshcat, make_scenario(terrain), extent=(-0.5, 1.5, -0.5, 0.5))
    paths = {"step": ["environment/terrain/low", "environment/terrain/high"]}
    for p in paths.get(terrain.kind, ["environment/terrain/ground"]):
        assert meshcat.HasPath(p), p


def test_slope_box_top_face_is_the_terrain() -> None:
    terrain = Terrain(kind="slope", height=0.1, slope_angle_deg=10.0, slope_direction_deg=30.0)
    extent = (-0.5, 2.5, -1.0, 1.0)
    model = TerrainModel(terrain)
    box, X_WB = slope_box(model, extent)
    half = np.array([box.width(), box.depth(), box.height()]) / 2
    corners = np.array([[sx, sy, 1.0] for sx in (-1, 1) for sy in (-1, 1)]) * half
    p_W = np.array([X_WB.multiply(c) for c in corners])
    np.testing.assert_allclose(p_W[:, 2], model.height(p_W[:, 0], p_W[:, 1]), atol=1e-12)
    # The top face covers the extent: its x-y footprint contains the extent's corners.
    R = X_WB.rotation().matrix()
    for x in extent[:2]:
        for y in extent[2:]:
            q = np.array([x, y, float(model.height(x, y))])
            local = R.T @ (q - X_WB.translation())
            assert np.all(np.abs(local[:2]) <= half[:2] + 1e-9), local
