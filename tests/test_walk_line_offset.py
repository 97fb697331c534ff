"""The walking landing line (`ControllerGains.walk_line_max_offset`, the scenario's
`simulation.walk_line_max_offset`): a trot's landing pair moves across its support line
so that its point-foot stance leaves with the horizon's velocity across the line,
from the touchdown state the standing pair's point-foot stance carries the CoM to."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from drake_locomotion.control.horizon import HorizonSchedule, schedule_lists
from drake_locomotion.diagrams.multibody import add_multibody_loop
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.scenario import ScenarioError, load_scenario
from drake_locomotion.systems.controller_gains import ControllerGains, scenario_gains
from drake_locomotion.terrain import TerrainModel

G = -float(GRAVITY[2])
# The built-in model's hips: FL, FR, HL, HR (x, y) [m].
HIPS = np.array([[0.3, 0.15], [0.3, -0.15], [-0.3, 0.15], [-0.3, -0.15]])
# A 0.5 s stance of the landing pair; the standing pair's last 0.25 s (the swing's
# later half, where the line is solved: controller_swing.WALK_LINE_FROM).
DT, STEPS, STANDING = 0.05, 10, 5


def _controller(max_offset: float):
    scenario = load_scenario(
        scenario_text=f"{{simulation: {{plant: multibody, walk_line_max_offset: {max_offset}}}}}"
    )
    loop = add_multibody_loop(DiagramBuilder(), scenario, TerrainModel(scenario.terrain))
    ctrl = loop.controller
    # Point feet (no rolling), so that the pendulum below is the exact reference.
    ctrl._gains = dataclasses.replace(ctrl._gains, landing_rolling_feet=False)
    return ctrl


def _trot_horizon(
    height: float, advance: float, standing: int = STANDING, pairs=([0, 3], [1, 2])
) -> HorizonSchedule:
    """FL + HR (`pairs[0]`) stand for `standing` samples, then FR + HL (`pairs[1]`) for
    STEPS, each pair under its
    hips about a CoM at rest at the origin (the second pair's midpoint `advance`
    ahead), at constant height: zero acceleration, and the horizon's velocity 0 at the
    end."""
    n = standing + STEPS
    stance = np.zeros((n, 4), dtype=bool)
    stance[:standing, pairs[0]] = True
    stance[standing:, pairs[1]] = True
    foot = np.full((n, 4, 3), np.nan)
    for k in range(n):
        for leg in np.flatnonzero(stance[k]):
            x, y = HIPS[leg] + ((advance, 0.0) if k >= standing else (0.0, 0.0))
            foot[k, leg] = (x, y, 0.0)
    return HorizonSchedule(
        t0=0.0,
        dt=DT,
        n=n,
        stance=stance,
        heading=np.zeros(n),
        next_stance=np.array([[k if stance[k, leg] else -1 for leg in range(4)] for k in range(n)]),
        foot=foot,
        final_foot=np.zeros((4, 3)),
        t_end=n * DT,
        com_position=np.tile((0.0, 0.0, height), (n + 1, 1)),
        com_velocity=np.zeros((n + 1, 3)),
        com_acceleration=np.zeros((n, 3)),
    )


def _line(feet):
    """(midpoint (2), unit normal (2)) of a pair's horizontal line."""
    d = feet[0, :2] - feet[1, :2]
    return feet[:, :2].mean(axis=0), np.array([-d[1], d[0]]) / np.hypot(*d)


def _pendulum(d0, v0, omega, T):
    """The linear inverted pendulum across a line: (d, ḋ) after T from (d0, ḋ0)."""
    ch, sh = np.cosh(omega * T), np.sinh(omega * T)
    return d0 * ch + v0 / omega * sh, d0 * omega * sh + v0 * ch


def _offset(ctrl, info, c, c_dot, t=0.0):
    standing = int(info.stance[:, 0].sum())
    ctrl._schedule_lists = schedule_lists(info, np.repeat([0, 1], [standing, STEPS]))
    ctrl._swing_next[:] = [-1, standing, standing, -1]
    ctrl._walk_line = None
    p_feet = np.zeros((4, 3))
    p_feet[:, :2] = HIPS
    return ctrl._walking_line_offset(info, int(t / DT), t, [1, 2], [0, 3], c, c_dot, p_feet)


@pytest.mark.parametrize("vy", [0.02, -0.015])
def test_the_landing_line_catches_a_lateral_drift_as_the_pendulum_does(vy):
    h = 0.45
    omega = np.sqrt(G / h)
    info = _trot_horizon(h, advance=0.0)
    c, c_dot = np.array([0.0, 0.0, h]), np.array([0.0, vy, 0.0])
    shift = _offset(_controller(0.1), info, c, c_dot)
    # The reference: the standing pair's line pendulum (the velocity along the line
    # kept), then the landing pair's, whose line moved by e must stop the motion across
    # it at the stance's end (the horizon's velocity there is 0).
    mid1, n1 = _line(info.foot[0, [0, 3]])
    T1, T = STANDING * DT, STEPS * DT
    d, dv = _pendulum(float((c[:2] - mid1) @ n1), float(c_dot[:2] @ n1), omega, T1)
    u1 = np.array([n1[1], -n1[0]])
    along = float(c_dot[:2] @ u1)
    c_td = mid1 + d * n1 + along * T1 * u1
    v_td = dv * n1 + along * u1
    mid2, n2 = _line(info.foot[STANDING, [1, 2]])
    d2, v2 = float((c_td - mid2) @ n2), float(v_td @ n2)
    e_exact = d2 + v2 / (omega * np.tanh(omega * T))  # ḋ(T) = 0 for d0 = d2 - e
    assert abs(e_exact) < 0.1
    e = float(shift[:2] @ n2)
    assert np.allclose(shift[:2], e * n2)
    assert e == pytest.approx(e_exact, abs=0.004)
    # It moves the line toward the drift: the landing feet catch it.
    assert np.sign(shift[1]) == np.sign(vy)
    _, v_end = _pendulum(d2 - e, v2, omega, T)
    _, v_unshifted = _pendulum(d2, v2, omega, T)
    assert abs(v_end) < 0.1 * abs(v_unshifted)


def test_the_offset_is_held_within_its_bound():
    h = 0.45
    info = _trot_horizon(h, advance=0.0)
    shift = _offset(_controller(0.01), info, np.array([0.0, 0.0, h]), np.array([0.0, 0.3, 0.0]))
    assert np.hypot(*shift[:2]) == pytest.approx(0.01)


def test_off_a_swing_not_pair_to_pair_and_a_pace_give_no_offset():
    h = 0.45
    info = _trot_horizon(h, advance=0.0)
    c, c_dot = np.array([0.0, 0.0, h]), np.array([0.0, 0.1, 0.0])
    assert _offset(_controller(0.0), info, c, c_dot) is None
    ctrl = _controller(0.05)
    ctrl._schedule_lists = schedule_lists(info, np.repeat([0, 1], [STANDING, STEPS]))
    ctrl._swing_next[:] = [-1, STANDING, STANDING, -1]
    ctrl._walk_line = None
    p_feet = np.zeros((4, 3))
    assert ctrl._walking_line_offset(info, 0, 0.0, [1], [0, 2, 3], c, c_dot, p_feet) is None
    # A pace's side pairs (FL + HL standing, FR + HR swinging): no offset, where the
    # same drift over a trot's diagonals gets one.
    pace = _trot_horizon(h, advance=0.0, pairs=([0, 2], [1, 3]))
    ctrl._schedule_lists = schedule_lists(pace, np.repeat([0, 1], [STANDING, STEPS]))
    ctrl._swing_next[:] = [-1, STANDING, -1, STANDING]
    ctrl._walk_line = None
    p_feet[:, :2] = HIPS
    assert ctrl._walking_line_offset(pace, 0, 0.0, [1, 3], [0, 2], c, c_dot, p_feet) is None
    assert _offset(ctrl, info, c, c_dot) is not None


def test_no_offset_in_the_swing_s_first_half():
    # Touchdown 0.35 s away, more than half the landing stance's 0.5 s: not yet solved.
    h = 0.45
    info = _trot_horizon(h, advance=0.0, standing=7)
    c, c_dot = np.array([0.0, 0.0, h]), np.array([0.0, 0.02, 0.0])
    assert _offset(_controller(0.05), info, c, c_dot) is None
    # The same swing 0.1 s later (touchdown 0.25 s away) is solved.
    assert _offset(_controller(0.05), info, c, c_dot, t=0.1) is not None


def test_the_default_gain_is_on_and_the_scenario_field_replaces_it():
    gains = ControllerGains()
    assert gains.walk_line_max_offset == pytest.approx(0.05)
    assert scenario_gains(load_scenario(), gains) is gains
    chosen = scenario_gains(
        load_scenario(scenario_text="{simulation: {walk_line_max_offset: 0.04}}"), gains
    )
    assert chosen.walk_line_max_offset == pytest.approx(0.04)
    off = scenario_gains(
        load_scenario(scenario_text="{simulation: {walk_line_max_offset: 0}}"), gains
    )
    assert off.walk_line_max_offset == 0.0


@pytest.mark.parametrize("value", [-0.01, 0.5, "wide"])
def test_a_bad_value_is_one_error_naming_the_field(value):
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text=f"{{simulation: {{walk_line_max_offset: {value}}}}}")
    assert "walk_line_max_offset" in str(err.value)
    assert "\n" not in str(err.value)
