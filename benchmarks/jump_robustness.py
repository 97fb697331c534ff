"""How long a jump survives under full physics, over small changes of its start: the
multibody runs of `jump_diagnosis.py` from start points shifted sideways by a few
millimetres (the plan is almost the same, the closed loop is chaotic: one run's fall
time says little), per set of `ControllerGains` overrides. Prints, per set, each run's
fall time (or none) and airborne flights, and their mean; with `--takeoff N` each
run's v_z at its flight N's take-off.

Examples:
  python benchmarks/jump_robustness.py --gains "stance_slip_kd=0;stance_slip_kd=400"
  python benchmarks/jump_robustness.py --offsets 0,0.002,-0.002 --duration 5
  python benchmarks/jump_robustness.py --scenario step_transition --takeoff 1 \
      --extra "simulation: {landing_gap_pair_only: true, landing_gap_timed: true}"
  python benchmarks/jump_robustness.py --contact_approximation similar
  python benchmarks/jump_robustness.py \
      --extra "{};mpc: {support_line: {point_feet_in_flights: true}}"
"""

from __future__ import annotations

import argparse
import itertools
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

DIAGNOSIS = Path(__file__).with_name("jump_diagnosis.py")
# A run without a fall reaches the target when its CoM ends this close to it [m] (the
# issue's 5 cm).
REACH = 0.05


def one_run(
    scenario: str, gains: str, dy: float, duration: float, simulation: str = "", extra: str = ""
) -> tuple[float | None, int | None, float | None, float | None]:
    """(fall time or None, airborne flights or None if its report failed, the CoM's
    distance to the target at the end [m] or None, the largest roll or pitch [deg] or
    None) of one
    jump_diagnosis run; `simulation`: entries of a scenario `simulation:` mapping
    merged over the scenario's, e.g. "contact_approximation: similar"; `extra`: more
    top-level entries of the scenario text, e.g. "mpc: {terminal_weight: 5}"."""
    contact = f", simulation: {{{simulation}}}" if simulation else ""
    more = f", {extra}" if extra not in ("", "{}") else ""
    text = "{task: {start: [0.0, " + repr(dy) + "]}" + contact + more + "}"
    run = subprocess.run(
        [sys.executable, str(DIAGNOSIS), "--scenario", scenario, "--duration", str(duration)]
        + ["--gains", gains, "--scenario_text", text],
        capture_output=True,
        text=True,
    )
    out = run.stdout
    if "did not solve" in run.stderr[-500:]:
        # A start whose closed-loop plan (`simulation.closed_loop_timing`) does not
        # solve: `simulation.run` raises there too. NaN: no run, left out of the mean.
        print(f"dy = {dy}: the plan at its solved durations did not solve", file=sys.stderr)
        return float("nan"), None, None, None
    # The fall line comes first: a later failure of the per-flight report keeps it.
    if not re.match(r"(fell at|no fall)", out):
        raise RuntimeError(f"jump_diagnosis failed (dy = {dy}): {run.stderr[-500:]}")
    fell = re.match(r"fell at ([0-9.]+)", out)
    flights = len(re.findall(r"\| run ", out)) if run.returncode == 0 else None
    error = re.search(r"CoM to the target at the end: ([0-9.]+)", out)
    tilt = re.search(r"largest roll/pitch: ([0-9.]+)", out)
    # Per planned flight the run's take-off v_z (jump_diagnosis's "| run t v=(x,y,z)").
    TAKEOFF_VZ[(scenario, gains, dy, extra)] = [
        float(v) for v in re.findall(r"\| run [0-9.]+ v=\([-0-9.]+,[-0-9.]+,([-0-9.]+)\)", out)
    ]
    return (
        (float(fell.group(1)) if fell else None),
        flights,
        (float(error.group(1)) if error else None),
        (float(tilt.group(1)) if tilt else None),
    )


# (scenario, gains, dy, extra) -> the run's take-off v_z per flight [m/s] (`one_run`).
TAKEOFF_VZ: dict = {}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="jump_slope")
    parser.add_argument("--duration", type=float, default=7.0)
    parser.add_argument(
        "--gains", default="", help="';'-separated sets of ControllerGains overrides"
    )
    parser.add_argument("--offsets", default="0,0.002,-0.002,0.004", help="start y offsets [m]")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument(
        "--takeoff", type=int, default=None, help="also print each run's v_z at this flight"
    )
    parser.add_argument(
        "--contact_approximation", default="", help="lagged, similar, sap or tamsi (scenario's)"
    )
    parser.add_argument(
        "--contact_dissipation", type=float, default=None, help="[s/m] (scenario's)"
    )
    parser.add_argument(
        "--extra",
        default="",
        help="';'-separated sets of top-level scenario entries ({} for none), each run"
        " with every --gains set",
    )
    args = parser.parse_args(argv)
    simulation = ", ".join(
        f"{key}: {value}"
        for key, value in (
            ("contact_approximation", args.contact_approximation),
            ("contact_dissipation", args.contact_dissipation),
        )
        if value not in ("", None)
    )
    sets = list(itertools.product(args.gains.split(";"), args.extra.split(";")))
    offsets = [float(x) for x in args.offsets.split(",")]
    cases = list(itertools.product(sets, offsets))
    with ThreadPoolExecutor(args.jobs) as pool:
        results = list(
            pool.map(
                lambda c: one_run(args.scenario, c[0][0], c[1], args.duration, simulation, c[0][1]),
                cases,
            )
        )
    for gains, extra in sets:
        every = [r for (g, _), r in zip(cases, results) if g == (gains, extra)]
        rows = [r for r in every if not (r[0] is not None and r[0] != r[0])]
        times = [args.duration if t is None else t for t, _, _, _ in rows] or [float("nan")]
        runs = ", ".join(
            "no plan"
            if t is not None and t != t
            else f"{'none' if t is None else f'{t:.2f}'} ({'?' if n is None else n})"
            for t, n, _, _ in every
        )
        reached = sum(t is None and e is not None and e <= REACH for t, _, e, _ in rows)
        errors = ", ".join(
            "?" if e is None else f"{100 * e:.1f}" for t, _, e, _ in rows if t is None
        )
        tilts = ", ".join("?" if a is None else f"{a:.1f}" for t, _, _, a in rows if t is None)
        label = gains or "defaults"
        if extra not in ("", "{}"):
            label += f" + {extra}"
        print(
            f"{label}: fell at [s] (flights) {runs};"
            f" mean {sum(times) / len(times):.2f} s (no fall counted as {args.duration});"
            f" {reached} of {len(rows)} end within {REACH} m of the target"
            + (f" (no-fall runs end {errors} cm from it" if errors else "")
            + (f", largest roll/pitch {tilts} deg)" if errors else "")
        )
        if args.takeoff is not None:
            vz = [
                TAKEOFF_VZ.get((args.scenario, gains, dy, extra), [])
                for (g, dy) in cases
                if g == (gains, extra)
            ]
            print(
                f"  take-off {args.takeoff} v_z [m/s]: "
                + ", ".join(f"{v[args.takeoff]:.2f}" if len(v) > args.takeoff else "-" for v in vz)
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
