"""Per-tick profile of the whole-body controller inside the full-physics loop: the
reactive loop of apps/simulate.py (`build_multibody_diagram`) simulated for `--duration`
under cProfile (only `Simulator.AdvanceTo` profiled, not the build), every function's
time divided by the number of controller ticks (`QuadrupedController._update` calls).
cProfile's own cost (~0.5-1 us per Python call) inflates the figures of functions that
make many small calls; compare functions against each other, not against
`multibody_bench.py`. Nothing is asserted.

Examples:
  python benchmarks/controller_tick_profile.py --scenario push_recovery --duration 2
  python benchmarks/controller_tick_profile.py --duration 2 --sort tottime --top 40

Prints the number of ticks, the profiled CPU per tick, then the `--top` functions by
`--sort` (cumulative or tottime): calls per tick, own us per tick, cumulative us per
tick, file:line(function).
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
from pathlib import Path

from pydrake.systems.analysis import Simulator

import drake_locomotion
from drake_locomotion.diagrams.multibody import build_multibody_diagram
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import load_scenario
from drake_locomotion.terrain import TerrainModel

ROOT = Path(drake_locomotion.__file__).resolve().parents[1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery", help="scenario file in scenarios/")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated time [s]")
    parser.add_argument("--sort", default="cumulative", choices=("cumulative", "tottime"))
    parser.add_argument("--top", type=int, default=60, help="functions printed")
    parser.add_argument("--min_us", type=float, default=2.0, help="hide functions under this")
    args = parser.parse_args(argv)
    scenario = load_scenario(ROOT / "scenarios" / f"{args.scenario}.yaml")
    terrain = TerrainModel(scenario.terrain)
    plan = plan_long_term(scenario, name=args.scenario).plan
    built = build_multibody_diagram(scenario, plan, terrain)
    simulator = Simulator(built.diagram)
    simulator.set_target_realtime_rate(0.0)
    simulator.Initialize()
    profile = cProfile.Profile()
    profile.enable()
    simulator.AdvanceTo(args.duration)
    profile.disable()
    stats = pstats.Stats(profile)
    ticks = next(
        (
            calls[1]
            for (path, _line, name), calls in stats.stats.items()
            if name == "_update" and path.endswith("quadruped_controller.py")
        ),
        0,
    )
    if not ticks:
        print("no controller tick profiled")
        return 1
    print(
        f"{args.scenario}: {args.duration:.2f} s simulated, {ticks} controller ticks, "
        f"profiled CPU {1e6 * stats.total_tt / ticks:.0f} us per tick"
    )
    rows = []
    for (path, line, name), (_cc, ncalls, tt, ct, _callers) in stats.stats.items():
        rows.append((ncalls / ticks, 1e6 * tt / ticks, 1e6 * ct / ticks, path, line, name))
    key = 2 if args.sort == "cumulative" else 1
    rows.sort(key=lambda r: -r[key])
    print(f"{'calls/tick':>10} {'own us':>8} {'cum us':>8}  function")
    shown = 0
    for calls, own, cum, path, line, name in rows:
        if max(own, cum) < args.min_us:
            continue
        where = Path(path).name if path != "~" else ""
        print(f"{calls:10.2f} {own:8.1f} {cum:8.1f}  {where}:{line}({name})")
        shown += 1
        if shown >= args.top:
            break
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
