"""The take-off stroke aimed at the legs' reach on the plan's flight arc
(`control.takeoff.plan_arc_point`, `arc_stroke`; `simulation.takeoff_arc_stroke`): the
arc's point at the reach height, and a point-mass stance that tracks the stroke's
reference with its push-off leaves there and flies the plan's flight (apex, landing
time), where a push that leaves at the reach as soon as it can, or at the plan's
take-off time, does not."""

import numpy as np
import pytest

from drake_locomotion.control.takeoff import (
    arc_stroke,
    landing_place_acceleration,
    plan_arc_point,
)
from drake_locomotion.scenario import load_scenario
from drake_locomotion.scenario.tree import ScenarioError
from drake_locomotion.systems.controller_gains import ControllerGains, scenario_gains

G = 9.81
# step_transition's straddle take-off (round 20): the plan leaves at 3.10 s from 0.695
# m at 1.67 m/s; the hind leg's reach ends the stroke at 0.60 m; the legs give 26-30.
ARC = (0.695, 1.67, 3.10)
Z_REACH = 0.60
A_LEG = 26.0
A_MAX = 30.0
DT = 1e-4


def plan_z(t):
    z_to, v_to, t_to = ARC
    return z_to + v_to * (t - t_to) - 0.5 * G * (t - t_to) ** 2


def landing_time(t0, z0, v0, z_land):
    """When a ballistic flight from (t0, z0, v0) comes down through z_land."""
    return t0 + (v0 + np.sqrt(v0 * v0 + 2.0 * G * (z0 - z_land))) / G


@pytest.mark.parametrize("z", [0.55, 0.60, 0.695, 0.75])
def test_plan_arc_point_lies_on_the_plans_arc(z):
    t, v = plan_arc_point(*ARC, z, G)
    z_to, v_to, t_to = ARC
    assert plan_z(t) == pytest.approx(z, abs=1e-12)
    assert v == pytest.approx(v_to - G * (t - t_to), abs=1e-12)
    assert v >= 0.0
    # Below the take-off height it is before the take-off, faster, the same apex.
    assert (t < t_to) == (z < z_to)
    assert z + v * v / (2 * G) == pytest.approx(z_to + v_to * v_to / (2 * G), abs=1e-12)


def test_plan_arc_point_above_the_apex_is_the_apex():
    t, v = plan_arc_point(*ARC, 2.0, G)
    assert v == 0.0 and t == pytest.approx(ARC[2] + ARC[1] / G)


def _stance(t0, z0, v0, law, kp=400.0, kd=40.0):
    """A point-mass stance from (t0, z0, v0) under `law` (t, z, v) -> (reference,
    push-off acceleration): z̈ = max(a_ref + kp (z_ref - z) + kd (v_ref - v), a_push),
    within [-g, A_MAX]; it lifts off at the legs' reach. Returns (t, z, v) there."""
    t, z, v = t0, z0, v0
    while z < Z_REACH and t < 4.0:
        (z_r, v_r, a_r), a_push = law(t, z, v)
        a = max(a_r + kp * (z_r - z) + kd * (v_r - v), a_push)
        a = min(max(a, -G), A_MAX)
        v += a * DT
        z += v * DT
        t += DT
    return t, z, v


def _arc_law(t, z, v):
    ref, a, _, _ = arc_stroke(t, z, v, Z_REACH, ARC, A_LEG, G)
    return ref, a


def test_arc_stroke_flies_the_plans_flight_from_the_stance_low():
    """From the straddle's low (0.52 m at rest, 0.25 s before the plan's take-off) the
    stance on the stroke's reference leaves at the reach on the plan's arc: the plan's
    energy (apex) and its landing time on the top (0.755 m)."""
    t_lo, z_lo, v_lo = _stance(2.85, 0.52, 0.0, _arc_law)
    t_star, v_star = plan_arc_point(*ARC, Z_REACH, G)
    assert t_lo == pytest.approx(t_star, abs=0.015)
    assert v_lo == pytest.approx(v_star, rel=0.03)
    apex = z_lo + v_lo * v_lo / (2 * G)
    assert apex == pytest.approx(ARC[0] + ARC[1] ** 2 / (2 * G), abs=0.01)
    z_land = 0.755
    plan_land = landing_time(ARC[2], ARC[0], ARC[1], z_land)
    assert landing_time(t_lo, z_lo, v_lo, z_land) == pytest.approx(plan_land, abs=0.02)


def test_pushes_that_leave_at_once_or_at_the_plans_time_miss_the_landing():
    """What the law replaces: a full push from the low at once (it has the energy but
    leaves early) lands early, and one timed to leave at the reach at the plan's
    take-off time with the plan's energy lands late."""
    z_land = 0.755
    plan_land = landing_time(ARC[2], ARC[0], ARC[1], z_land)
    v_energy = plan_arc_point(*ARC, Z_REACH, G)[1]

    def at_once(t, z, v):
        return (z, v, 0.0), A_MAX if v < v_energy else 0.0

    t_lo, z_lo, v_lo = _stance(2.85, 0.52, 0.0, at_once)
    assert landing_time(t_lo, z_lo, v_lo, z_land) < plan_land - 0.1
    # Leaving at the plan's take-off time at the reach with the same apex.
    assert landing_time(ARC[2], Z_REACH, v_energy, z_land) > plan_land + 0.04


def test_arc_stroke_holds_the_low_before_the_stroke_then_pushes():
    t_star, v_star = plan_arc_point(*ARC, Z_REACH, G)
    early = t_star - v_star / A_LEG - 0.05
    ref, a, _, _ = arc_stroke(early, 0.55, 0.3, Z_REACH, ARC, A_LEG, G)
    assert a == 0.0
    assert ref == pytest.approx((Z_REACH - v_star**2 / (2 * A_LEG), 0.0, 0.0))
    # In the stroke: its reference from the low, and a push toward v* by t*.
    start = t_star - v_star / A_LEG
    ref, a, _, _ = arc_stroke(start + 1e-9, 0.55, 0.3, Z_REACH, ARC, A_LEG, G)
    assert ref == pytest.approx((Z_REACH - v_star**2 / (2 * A_LEG), 0.0, A_LEG), abs=1e-6)
    assert a == pytest.approx((v_star**2 - 0.09) / (2 * (Z_REACH - 0.55)))
    ref, a, _, _ = arc_stroke(t_star - 1e-9, 0.59, 2.0, Z_REACH, ARC, A_LEG, G)
    assert ref[0] == pytest.approx(Z_REACH, abs=1e-6) and ref[1] == pytest.approx(v_star)
    assert a > 0.0
    # v* reached: no push.
    assert arc_stroke(t_star - 0.01, 0.59, 2.2, Z_REACH, ARC, A_LEG, G)[1] == 0.0


def test_takeoff_arc_stroke_field():
    gains = ControllerGains()
    assert gains.takeoff_arc_stroke == 0.0
    assert scenario_gains(load_scenario(), gains).takeoff_arc_stroke == 0.0
    text = "{simulation: {takeoff_arc_stroke: 26}}"
    assert scenario_gains(load_scenario(scenario_text=text), gains).takeoff_arc_stroke == 26.0
    for value in ("-1", "100", "fast"):
        with pytest.raises(ScenarioError) as err:
            load_scenario(scenario_text=f"{{simulation: {{takeoff_arc_stroke: {value}}}}}")
        message = str(err.value)
        assert "\n" not in message and "simulation.takeoff_arc_stroke" in message


def test_landing_place_acceleration_lands_on_the_plans_place():
    """From a robot 9 cm behind at v_x 0.39 (plan 0.60), the stroke's horizontal push
    leaves at the velocity that, after the stroke and the flight, lands on the plan's
    landing place."""
    c, v = np.array([1.0, 0.02]), np.array([0.39, 0.05])
    s, flight, land = 0.08, 0.44, np.array([1.40, 0.0])
    a = landing_place_acceleration(c, v, s, flight, land)
    v_lo = v + a * s
    x_lo = c + v * s + 0.5 * a * s * s
    np.testing.assert_allclose(x_lo + v_lo * flight, land, atol=1e-12)
    assert a[0] > 0.0 and a[1] < 0.0


def test_takeoff_arc_stroke_xy_field():
    gains = ControllerGains()
    assert not gains.takeoff_arc_stroke_xy
    text = "{simulation: {takeoff_arc_stroke_xy: true}}"
    assert scenario_gains(load_scenario(scenario_text=text), gains).takeoff_arc_stroke_xy
    with pytest.raises(ScenarioError) as err:
        load_scenario(scenario_text="{simulation: {takeoff_arc_stroke_xy: sideways}}")
    assert "\n" not in str(err.value) and "simulation.takeoff_arc_stroke_xy" in str(err.value)
