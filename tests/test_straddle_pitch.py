"""The straddling stance's pitch reference: `simulation.straddle_pitch_time` (the gain
`ControllerGains.straddle_pitch_time`). In step_transition's stance straddling the
step's edge (front-left foot on the top, hind-right below) the attitude target is the
terrain pitch, nose-up by `max_terrain_pitch` (9.7°); as a set point under the whole
robot's momentum damping the torso held -2° to -3.4° there, and the hind leg ran out of
reach low (docs/notes/full_physics.md, round 17 and round 18)."""

import sys

import numpy as np
import pytest
from helpers import ROOT, STEP_TRANSITION_MPC_OFF

from drake_locomotion.control.pitch_reference import PitchRamp

GAPS = "landing_gap_pair_only: true, landing_gap_timed: true"


@pytest.mark.parametrize("rate0", [0.0, -0.8, 1.5])
def test_the_ramp_meets_its_six_boundary_values(rate0):
    ramp = PitchRamp(t0=1.0, duration=0.25, theta0=0.03, rate0=rate0, theta1=-0.17)
    th, dth, ddth = ramp.sample(1.0)
    np.testing.assert_allclose([th, dth, ddth], [0.03, rate0, 0.0], atol=1e-12)
    th, dth, ddth = ramp.sample(1.25 - 1e-12)
    np.testing.assert_allclose([th, dth, ddth], [-0.17, 0.0, 0.0], atol=1e-6)
    assert ramp.sample(2.0) == (-0.17, 0.0, 0.0)


def test_the_ramp_rate_and_acceleration_are_its_derivatives():
    ramp = PitchRamp(t0=0.0, duration=0.2, theta0=0.0, rate0=-0.4, theta1=-0.17)
    h = 1e-6
    for t in np.linspace(0.01, 0.19, 7):
        th_p, dth_p, _ = ramp.sample(t + h)
        th_m, dth_m, _ = ramp.sample(t - h)
        _, dth, ddth = ramp.sample(t)
        assert dth == pytest.approx((th_p - th_m) / (2 * h), abs=1e-6)
        assert ddth == pytest.approx((dth_p - dth_m) / (2 * h), abs=1e-4)


def _straddle_takeoff(pitch_time: float) -> dict:
    """step_transition with the two landing-gap flags to just past its second take-off
    (from the straddling pair): the torso's pitch [rad] and the CoM's height [m] when
    the take-off window opens (0.12 s before the plan's take-off), the pitch target
    there, and the CoM's height at the take-off (no foot on the ground)."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from jump_diagnosis import GAP, diagnosis_case, diagnosis_parser, planned_flights, record

    # On the every-tick controller the option was measured on (round 18's helper pitch):
    # under the split rate (the default) this run falls before its straddle take-off.
    # The file's other round-21 options off: the pitch reference alone.
    text = (
        f"{{mpc: {{{STEP_TRANSITION_MPC_OFF}}}, simulation: {{{GAPS},"
        f" straddle_pitch_time: {pitch_time}, force_every: 1, landing_low_flight_margin: 0.0}}}}"
    )
    args = diagnosis_parser("", 3.06, gains=False).parse_args(
        ["--scenario", "step_transition", "--scenario_text", text]
    )
    scenario, plan = diagnosis_case(args)
    k0, _ = planned_flights(plan)[1]
    t_window = float(plan.times[k0]) - 0.12
    log = record(scenario, plan, args.duration, False)
    assert not log["fell"]
    t = log["t"]
    i = int(np.searchsorted(t, t_window))
    airborne = np.flatnonzero(~(log["gap"] < GAP).any(axis=1) & (t > t_window))
    assert airborne.size, "no take-off from the straddle"
    return {
        "pitch": float(log["rpy"][i][1]),
        "c_z": float(log["c"][airborne[0], 2]),
    }


@pytest.mark.slow
def test_the_straddle_holds_its_pitch_and_the_hind_leg_leaves_higher():
    from drake_locomotion.systems.controller_gains import ControllerGains

    target = -ControllerGains().max_terrain_pitch
    on = _straddle_takeoff(0.25)
    off = _straddle_takeoff(0.0)
    # With the reference the torso is within 2° of the nose-up target when the push
    # begins; as a set point it is more than 5° short of it.
    assert abs(on["pitch"] - target) < np.radians(2.0), np.degrees(on["pitch"])
    assert abs(off["pitch"] - target) > np.radians(5.0), np.degrees(off["pitch"])
    # The hind hip sits lower by about L sin θ: the take-off (on the hind leg's reach)
    # leaves from a CoM at least 1.5 cm higher.
    assert on["c_z"] > off["c_z"] + 0.015, (on["c_z"], off["c_z"])


def _stub(affine: bool, target: float):
    """The state `StancePhases._stance_pitch` reads, on a terrain that is (not) a plane
    with a constant terrain pitch `target` [rad]."""
    import types

    from drake_locomotion.systems.controller_gains import ControllerGains

    return types.SimpleNamespace(
        _terrain_pitch=lambda c, heading: target,
        _gains=ControllerGains(straddle_pitch_time=0.2),
        _terrain=types.SimpleNamespace(is_affine=affine),
        _pitch_time=None,
        _pitch_ramp=None,
        _period=0.001,
        _force_every=1,
        _p_feet=np.array(
            [[0.3, 0.15, 0.0], [0.3, -0.15, 0.0], [-0.3, 0.15, 0.0], [-0.3, -0.15, 0.0]]
        ),
    )


def test_the_reference_starts_at_the_measured_pitch_off_a_plane_only():
    from drake_locomotion.systems.controller_stance import StancePhases

    target = -0.17
    # The torso pitched 0.05 rad nose-down (R_y), turning nose-up at 0.3 rad/s.
    cp, sp = np.cos(0.05), np.sin(0.05)
    R = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    w = np.array([0.0, -0.3, 0.0])
    step = _stub(False, target)
    pitch, track = StancePhases._stance_pitch(step, 1.0, np.zeros(3), 0.0, R, w, [0, 3])
    assert pitch == pytest.approx(0.05) and track[0] == pytest.approx(-0.3)
    # The two feet's line (front-left to hind-right) as the projection's direction.
    np.testing.assert_allclose(track[2], np.array([0.6, 0.3, 0.0]) / np.hypot(0.6, 0.3))
    # At the ramp's end (the stance's ticks in between) the target, at rest.
    step._pitch_time = 1.2 - 0.001
    pitch, track = StancePhases._stance_pitch(step, 1.2, np.zeros(3), 0.0, R, w, [0, 3])
    assert pitch == pytest.approx(target) and track[:2] == (0.0, 0.0)
    # After a gap (a flight) the next stance starts again from the measured pitch.
    pitch, _ = StancePhases._stance_pitch(step, 1.5, np.zeros(3), 0.0, R, w, [0, 3])
    assert pitch == pytest.approx(0.05)
    # On a plane (a slope's constant pitch) the target stays a set point.
    assert StancePhases._stance_pitch(_stub(True, target), 1.0, np.zeros(3), 0.0, R, w, [0, 3]) == (
        target,
        None,
    )
