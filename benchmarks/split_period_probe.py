"""Why the split rate (`simulation.force_every` > 1) fails MPC periods: one multibody run
(apps/simulate.py's diagram) with every controller tick recorded (time, whether it
decided, the actuation, the feet in contact, the largest torque over its limit, and at
a tick that did not decide, "the shadow": the actuation a decision would have given at
that tick, computed on a copy of the controller's state and thrown away), every MPC
period (time, success) and the push windows, written to an .npz file; `--summary F`
prints, per window of the run (pushed or not, around failed periods), the decided
share of ticks and the torque-tick error (|shadow - torque tick|, per joint, N·m).

The shadow's decision runs on a clone of the discrete state and the controller's
Python attributes are restored after it, so the recorded run is the split's own
(`--check A B` compares two records' actuation to the bit: a run with and one without
`--shadow`). Nothing is asserted.

Examples:
  python benchmarks/split_period_probe.py --scenario push_recovery_3x --duration 20 \\
      --scenario_text '{simulation: {force_every: 2}}' --shadow --output /tmp/split.npz
  python benchmarks/split_period_probe.py --summary /tmp/split.npz
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from multibody_torques import advance_multibody, multibody_case

import drake_locomotion
from drake_locomotion.systems.mpc_system import MpcSystem
from drake_locomotion.systems.quadruped_controller import QuadrupedController

ROOT = Path(drake_locomotion.__file__).resolve().parents[1]


def _snapshot(controller) -> tuple:
    """The controller's Python attributes, arrays copied, lists' lengths."""
    saved = {}
    for name, value in vars(controller).items():
        if isinstance(value, np.ndarray):
            saved[name] = (value, value.copy())
        elif isinstance(value, list):
            saved[name] = (value, len(value))
        else:
            saved[name] = (value, None)
    return saved


def _restore(controller, saved: dict) -> None:
    for name, (value, copy) in saved.items():
        if isinstance(value, np.ndarray):
            value[...] = copy
        elif isinstance(value, list):
            del value[copy:]
        setattr(controller, name, value)


def record(name: str, duration: float, text: str, shadow: bool) -> dict:
    rows = {
        k: []
        for k in (
            "t",
            "decided",
            "tau",
            "contact",
            "ratio",
            "shadow",
            "age",
            "stance",
            "shadow_stance",
        )
    }
    periods = []
    update = QuadrupedController._update
    mpc_update = MpcSystem._update

    def recorded(self, context, discrete_state):
        t = context.get_time()
        due = self._decision_due(context, t)
        shadow_tau = np.full(len(self._effort), np.nan)
        shadow_stance = np.full(4, np.nan)
        if shadow and not due:
            scratch = discrete_state.Clone()
            saved = _snapshot(self)
            self._decision = None
            update(self, context, scratch)
            shadow_tau = scratch.get_value(self._actuation_group).copy()
            shadow_stance = scratch.get_value(self._stance_group).copy()
            _restore(self, saved)
        before = self.decisions
        age = t - self._decision.t if self._decision is not None else 0.0
        update(self, context, discrete_state)
        tau = discrete_state.get_value(self._actuation_group).copy()
        rows["t"].append(t)
        rows["decided"].append(self.decisions > before)
        rows["tau"].append(tau)
        rows["contact"].append(np.array(self.last_contact, dtype=bool))
        rows["ratio"].append(float(np.max(np.abs(tau) / self._effort)))
        rows["shadow"].append(shadow_tau)
        rows["shadow_stance"].append(shadow_stance)
        rows["stance"].append(discrete_state.get_value(self._stance_group).copy())
        rows["age"].append(0.0 if self.decisions > before else age)

    def mpc_recorded(self, context, state):
        mpc_update(self, context, state)
        solution = state.get_abstract_state(self._solution).get_value()
        periods.append((context.get_time(), float(solution.success)))

    scenario, plan = multibody_case(name, text)
    QuadrupedController._update = recorded
    MpcSystem._update = mpc_recorded
    try:
        built, cpu = advance_multibody(scenario, plan, duration)
    finally:
        QuadrupedController._update = update
        MpcSystem._update = mpc_update
    out = {k: np.array(v) for k, v in rows.items()}
    out["periods"] = np.array(periods)
    out["pushes"] = np.array([(t0, t1) for t0, t1, _ in built.planner.pushes.push_windows()])
    out["cpu_s"] = np.array(cpu)
    return out


def summary(r: dict) -> None:
    t, decided = r["t"], r["decided"].astype(bool)
    periods, pushes = r["periods"], r["pushes"]
    failed = periods[periods[:, 1] == 0.0, 0] if len(periods) else np.zeros(0)
    pushed = np.zeros(len(t), dtype=bool)
    for t0, t1 in pushes:
        pushed |= (t >= t0) & (t < t1)
    err = np.abs(r["shadow"] - r["tau"])
    has = ~np.isnan(err).any(axis=1)
    print(
        f"{len(t)} ticks, {decided.sum()} decided ({decided.mean():.1%}); {len(periods)}"
        f" MPC periods, {len(failed)} failed; CPU {float(r['cpu_s']):.2f} s"
    )
    print("failed periods at [s]:", " ".join(f"{x:.2f}" for x in failed))
    print("push windows [s]:", " ".join(f"[{a:.2f}, {b:.2f})" for a, b in pushes))

    def line(label, mask):
        m = mask & has
        e = err[m]
        if not m.any():
            print(f"  {label}: {mask.sum()} ticks, decided {decided[mask].mean():.1%}")
            return
        print(
            f"  {label}: {mask.sum()} ticks, decided {decided[mask].mean():.1%}, torque-tick"
            f" error [N·m] median {np.median(e.max(axis=1)):.2f}, p90"
            f" {np.percentile(e.max(axis=1), 90):.2f}, max {e.max():.2f}; max ratio"
            f" {r['ratio'][mask].max():.2f}"
        )

    line("all", np.ones(len(t), dtype=bool))
    line("pushed", pushed)
    line("not pushed", ~pushed)
    contact_change = np.zeros(len(t), dtype=bool)
    contact_change[1:] = (r["contact"][1:] != r["contact"][:-1]).any(axis=1)
    near = np.zeros(len(t), dtype=bool)
    for i in np.nonzero(contact_change)[0]:
        near[max(i - 10, 0) : i + 11] = True
    line("within 10 ticks of a contact change", near)
    line("farther from contact changes", ~near)
    if len(failed):
        pre = np.zeros(len(t), dtype=bool)
        for tf in failed:
            pre |= (t >= tf - 0.05) & (t < tf)
        line("the 50 ms before a failed period", pre)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--scenario", default="push_recovery_3x")
    parser.add_argument("--duration", type=float, default=20.0)
    parser.add_argument("--scenario_text", default="{}")
    parser.add_argument("--shadow", action="store_true", help="record the shadow decisions")
    parser.add_argument("--output", default=None, help="also write the per-tick record here (.npz)")
    parser.add_argument("--summary", default=None)
    parser.add_argument("--check", nargs=2, metavar=("A", "B"))
    args = parser.parse_args(argv)
    if args.summary:
        summary(dict(np.load(args.summary)))
        return 0
    if args.check:
        a, b = (dict(np.load(p)) for p in args.check)
        n = min(len(a["t"]), len(b["t"]))
        same = np.array_equal(a["tau"][:n], b["tau"][:n])
        print(f"{n} ticks: actuation {'equal to the bit' if same else 'differs'}")
        return 0 if same else 1
    out = record(args.scenario, args.duration, args.scenario_text, args.shadow)
    if args.output is not None:
        np.savez(args.output, **out)
    summary(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
