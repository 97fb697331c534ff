"""Durations and the number of steps as decisions (issue 13), measured against the
issue's targets, which are printed beside the figures. No assertion on time.

Cases:
  walk_flat       fixed durations vs free stance durations (walk_flat_free): feasible,
                  cost <= fixed, solve <= 2x fixed
  trot_free       2 m trot with free stance and aerial durations: solve <= 0.87 s
                  (1/10 of TOWR's 8.7 s with optimized durations on this machine)
  step_emergent   "walking trot" only, free flights, 0.23 m step: flight emerges at the
                  step; compared with the hand-timed step_transition (its own file)
  step_count      the fewest steps of walk_flat (planning/step_count.py), total time

Each solve is timed over --repeats from the same initial guess on a program built once
(wall clock and process time; medians). The machine is shared: the load average is
printed with the figures.

  PYTHONPATH=$PWD python benchmarks/free_timing_bench.py
  PYTHONPATH=$PWD python benchmarks/free_timing_bench.py --repeats 3 --json /tmp/ft.json
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np

from drake_locomotion.cli import write_json
from drake_locomotion.planning.check import check_plan, is_feasible
from drake_locomotion.planning.formulation import build_program, solution_vector_to_plan
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.problem import long_term_spec
from drake_locomotion.planning.solve import solve
from drake_locomotion.planning.step_count import fewest_steps
from drake_locomotion.planning.timing import snap_short_flights, timing_figures
from drake_locomotion.scenario import load_scenario
from drake_locomotion.visualization.timing_chart import plot_timing_chart

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"
# TOWR's 2 m trot with phase durations optimized, on this machine [s] (issue 13).
TOWR_FREE_DURATIONS_S = 8.7
# step_emergent with its flights taken away (stance still free): walking only.
WALKING_ONLY = (
    "{gait: {segments: [{kind: walking_trot, steps: 11, stance_duration: 0.5,"
    " timing: {stance_duration: [0.3, 0.6]}}]}}"
)


def timed_solve(scenario, repeats: int) -> dict:
    """Median wall and process time of `repeats` solves of one built program, from the
    same guess (free flights snapped as plan_long_term does), with the last solve's
    figures."""
    spec = long_term_spec(scenario)
    walls, cpus = [], []
    for _ in range(repeats):
        form = build_program(spec)
        z0 = form.prog.GetInitialGuess(form.decision_variables)
        form.sqp_solver()  # the QP structure is built outside the timing
        w, c = time.perf_counter(), time.process_time()
        result = solve(form, scenario.solver, initial_guess=z0)
        if spec.schedule.is_timed:
            result = snap_short_flights(form, scenario.solver, result)
        cpus.append(time.process_time() - c)
        walls.append(time.perf_counter() - w)
    plan = solution_vector_to_plan(form, result.z)
    ok = bool(result.success and is_feasible(check_plan(plan, spec)))
    return {
        "feasible": ok,
        "cost": float(result.cost),
        "iterations": int(result.info.get("iterations", 0)),
        "solve_wall_s": statistics.median(walls),
        "solve_cpu_s": statistics.median(cpus),
        "duration_s": plan.duration,
        "num_variables": form.prog.num_vars(),
        "timing": timing_figures(plan, scenario.robot.nominal_com_height),
    }


def flight_places(res) -> list[dict]:
    """Per step that flies: the CoM x at lift-off and touch-down and the footholds of
    the steps before and after the flight [m]."""
    plan = res.plan
    sos = np.asarray(plan.step_of_sample)
    out = []
    for j in timing_figures(plan, 0.0)["flight_steps"]:
        last = np.flatnonzero(sos == j)[-1] + 1
        land = np.flatnonzero(sos == j + 1)[0]
        out.append(
            {
                "step": int(j),
                "com_x_liftoff": float(plan.com_position[last, 0]),
                "com_x_touchdown": float(plan.com_position[land, 0]),
                "foothold_before": plan.footholds[j].round(3).tolist(),
                "foothold_after": plan.footholds[j + 1].round(3).tolist(),
            }
        )
    return out


def _row(label, value, target=""):
    if isinstance(value, float):
        value = f"{value:.4g}"
    print(f"  {label:<44} {value!s:<22} {target}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", help="write the figures to this JSON file")
    parser.add_argument(
        "--figure", help="write the timing chart of step_emergent and the hand-timed plan (PNG)"
    )
    args = parser.parse_args(argv)
    out: dict = {"load_average": os.getloadavg()}
    print(f"load average {os.getloadavg()[0]:.2f} (2 cores, shared)")

    fixed = timed_solve(load_scenario(SCENARIOS / "walk_flat.yaml"), args.repeats)
    free = timed_solve(
        load_scenario(SCENARIOS / "walk_flat_free.yaml", "walk_flat_free"), args.repeats
    )
    out["walk_flat"] = {"fixed": fixed, "free": free}
    print("walk_flat: fixed durations vs free stance durations [0.3, 0.7] s")
    _row(
        "fixed: feasible, cost, solve wall / cpu [s]",
        f"{fixed['feasible']}, {fixed['cost']:.5f},"
        f" {fixed['solve_wall_s']:.3f} / {fixed['solve_cpu_s']:.3f}",
    )
    _row("free: feasible", free["feasible"], "target: feasible")
    _row("free: cost", free["cost"], f"target: <= {fixed['cost']:.5f} (fixed)")
    ratio = free["solve_cpu_s"] / fixed["solve_cpu_s"]
    _row("free: solve wall / cpu [s]", f"{free['solve_wall_s']:.3f} / {free['solve_cpu_s']:.3f}")
    _row("free / fixed solve (cpu)", ratio, "target: <= 2")
    _row(
        "free: duration [s], iterations",
        f"{free['duration_s']:.3f}, {free['iterations']}",
        f"(fixed {fixed['duration_s']:.1f}, {fixed['iterations']})",
    )

    trot = timed_solve(load_scenario(SCENARIOS / "walk_flat_free.yaml", "trot_free"), args.repeats)
    out["trot_free"] = trot
    print("trot_free: 2 m trot, stance [0.3, 0.7] s and aerial [0, 0.2] s free")
    _row("feasible, cost", f"{trot['feasible']}, {trot['cost']:.5f}")
    _row(
        "solve wall / cpu [s]",
        f"{trot['solve_wall_s']:.3f} / {trot['solve_cpu_s']:.3f}",
        f"target: <= {TOWR_FREE_DURATIONS_S / 10:.2f} (TOWR {TOWR_FREE_DURATIONS_S} s)",
    )
    _row("steps that fly", trot["timing"]["flight_steps"])

    emergent_scenario = load_scenario(SCENARIOS / "step_emergent.yaml", "step_emergent")
    emergent = plan_long_term(emergent_scenario)
    robot = emergent_scenario.robot
    # The hand-timed plan in step_emergent's CoM band: its 0.3 s flights need the CoM
    # higher than the band lets it (Eq. 8), so the comparison is with step_transition's
    # own file (robot defaults), and whether it plans in the band is printed.
    hand_in_band = plan_long_term(
        load_scenario(
            SCENARIOS / "step_transition.yaml",
            scenario_text=(
                f"{{robot: {{com_height_min: {robot.com_height_min},"
                f" com_height_max: {robot.com_height_max},"
                f" nominal_com_height: {robot.nominal_com_height}}}}}"
            ),
        )
    )
    hand = plan_long_term(load_scenario(SCENARIOS / "step_transition.yaml"))
    walking = plan_long_term(
        load_scenario(
            SCENARIOS / "step_emergent.yaml",
            "step_emergent",
            scenario_text=WALKING_ONLY,
        )
    )
    figs = {
        "emergent": {
            "success": emergent.success,
            "cost": float(emergent.result.cost),
            "solve_time_s": emergent.result.solve_time_s,
            "final_position_error": float(
                np.linalg.norm(emergent.plan.com_position[-1, :2] - emergent.spec.final_position)
            ),
            **timing_figures(emergent.plan, robot.nominal_com_height),
            "flights": flight_places(emergent),
        },
        "hand_timed": {
            "plans_in_emergent_band": hand_in_band.success,
            "success": hand.success,
            "cost": float(hand.result.cost),
            **timing_figures(hand.plan, robot.nominal_com_height),
        },
        "walking_only": {"success": walking.success, "status": walking.result.status},
    }
    out["step_emergent"] = figs
    e, h = figs["emergent"], figs["hand_timed"]
    print("step_emergent: walking trot only, free flights [0, 0.3] s, 0.23 m step at x = 1.2 m")
    _row(
        "walking only (no flight allowed) plans", figs["walking_only"]["success"], "(expected: no)"
    )
    _row(
        "emergent: feasible, reaches target [m]",
        f"{e['success']}, {e['final_position_error']:.4f}",
        "target: feasible, reaches target",
    )
    _row("emergent: steps that fly", e["flight_steps"], "target: flight at the step")
    for f in e["flights"]:
        _row(
            f"  step {f['step']}: CoM x lift-off -> touch-down",
            f"{f['com_x_liftoff']:.3f} -> {f['com_x_touchdown']:.3f}",
        )
    _row("hand-timed plans in the emergent CoM band", h["plans_in_emergent_band"])
    _row("cost: emergent vs hand-timed (its file)", f"{e['cost']:.4f} vs {h['cost']:.4f}")
    _row("duration [s]: emergent vs hand-timed", f"{e['duration_s']:.3f} vs {h['duration_s']:.3f}")
    _row(
        "largest leg compression [m]: emergent vs hand",
        f"{e['leg_compression_max']:.4f} vs {h['leg_compression_max']:.4f}",
    )
    _row(
        "total flight [s]: emergent vs hand-timed",
        f"{sum(e['aerial_duration_s']):.3f} vs {sum(h['aerial_duration_s']):.3f}",
    )

    if args.figure:
        plot_timing_chart(
            [
                ("step_emergent (flight free)", emergent.plan),
                ("step_transition (by hand)", hand.plan),
            ],
            emergent_scenario,
            args.figure,
        )
        print(f"wrote {args.figure}")

    search = fewest_steps(load_scenario(SCENARIOS / "walk_flat.yaml"))
    out["step_count"] = search.summary()
    s = out["step_count"]
    print("step count search on walk_flat (fixed 0.5 s stance)")
    _row(
        "tries (steps: plans)",
        ", ".join(f"{t['segment_steps']}: {t['success']}" for t in s["tries"]),
    )
    _row(
        "fewest steps, total time [s]",
        f"{s['fewest_steps']}, {s['total_time_s']}",
        "target: fewest feasible; total time reported",
    )
    _row("search cpu [s]", s["search_cpu_time_s"])
    if args.json:
        write_json(args.json, out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
