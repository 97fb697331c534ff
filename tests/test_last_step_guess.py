"""The warm start's foothold of a step entering the MPC's horizon
(`mpc.last_step_guess_full_middle`): taken from the long-term plan at the middle of the
whole step, not of the one or two samples the horizon holds. With the middle of the cut
part, the reference time's lag puts the guess in the plan's step before, so the new step
repeats the previous foothold: in obstacle_dead_ahead a foot of that pair then stands
inside the obstacle (Eq. 17), and the hard QP linearized there is infeasible."""

from dataclasses import replace
from pathlib import Path

import drake_locomotion.planning.sqp as sqp
from drake_locomotion.obstacles import pair_clearance_eq17
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.point_mass import heading_frame
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.scenario import load_scenario
from drake_locomotion.simulation import run

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
ON = "{mpc: {last_step_guess_full_middle: true}}"


def test_an_entering_step_is_guessed_at_the_plans_next_foothold_clear_of_the_obstacle():
    """Point-mass obstacle_dead_ahead in closed loop with the option, every period's
    guess formed both ways, over the plan's steps. With the option, the last step's
    guessed foothold is at least 10 cm ahead of the step before it (the plan walks 18-21
    cm a step) and its pair's feet keep Eq. (17) within 1 cm, in every period; without it
    the guess repeats the previous foothold (under 5 cm ahead) with a foot over 10
    cm inside the grown obstacle in some period. And no period's hard QP is infeasible:
    no soft QP runs."""
    scenario = load_scenario(SCENARIOS / "obstacle_dead_ahead.yaml", scenario_text=ON)
    off = replace(scenario, mpc=replace(scenario.mpc, last_step_guess_full_middle=False))
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    spec_of = mpc._spec
    seen: list = []

    def spec(*args):
        out = spec_of(*args)
        mpc.scenario = off
        other = spec_of(*args)
        mpc.scenario = scenario
        state, steps = args[0], args[1]
        if len(steps) > 1 and state.plan_step + len(steps) <= len(plan.footholds):
            seen.append((out, other.guess_footholds))
        return out

    soft: list = []
    qp_of = sqp.SqpSolver._qp

    def qp(self, opts, *args):
        if args[-1] == "soft":
            soft.append(args[-1])
        return qp_of(self, opts, *args)

    mpc._spec, sqp.SqpSolver._qp = spec, qp
    try:
        result = run(scenario, plan, mpc=mpc, progress=False)
    finally:
        sqp.SqpSolver._qp = qp_of
    assert result.success
    assert len(seen) > 100
    ahead_on, ahead_off, clear_on, clear_off = [], [], [], []
    for out, other in seen:
        forward = heading_frame(float(out.headings[-1]))[0]
        lines = out.support_lines
        for guess, ahead, clear in (
            (out.guess_footholds, ahead_on, clear_on),
            (other, ahead_off, clear_off),
        ):
            ahead.append(float(forward @ (guess[-1][:2] - guess[-2][:2])))
            clear.append(pair_clearance_eq17(scenario.obstacles, guess[-1], lines[-1]))
    assert min(ahead_on) >= 0.10, min(ahead_on)
    assert min(clear_on) >= -0.01, min(clear_on)
    assert min(ahead_off) < 0.05 and min(clear_off) < -0.10, (min(ahead_off), min(clear_off))
    assert not soft


def test_without_a_vertical_cylinder_the_default_guess_is_the_horizons():
    """The option acts only among vertical cylinders (Eq. 17's feet rows): over
    point-mass walk_flat's closed loop with it on, every guessed stance is the
    horizon's own stance samples, also where the horizon holds only part of its last
    step (where the option would take the whole step's); with the post of
    obstacle_dead_ahead known to the MPC, those same horizons take the whole step's."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml", scenario_text=ON)
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    post = load_scenario(SCENARIOS / "obstacle_dead_ahead.yaml").obstacles[0]
    guessed = Mpc._guessed_stance
    calls: list = []

    def spy(self, state, i, steps):
        out = guessed(self, state, i, steps)
        self.obstacles = [post]
        with_post = guessed(self, state, i, steps)
        self.obstacles = []
        calls.append((out, steps[i][0], with_post))
        return out

    Mpc._guessed_stance = spy
    try:
        result = run(scenario, plan, mpc=mpc, progress=False)
    finally:
        Mpc._guessed_stance = guessed
    assert result.success
    assert all(out == horizon for out, horizon, _ in calls)
    assert sum(with_post > horizon for _, horizon, with_post in calls) > 10
