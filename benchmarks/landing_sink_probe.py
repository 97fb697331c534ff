"""What binds the MPC's take-off right after a landing under full physics (issue 12): runs
the scenario as benchmarks/jump_diagnosis.py does and, at the MPC period at `--probe`
(s; default the first period after the first touchdown of the run), re-solves that
period's program to convergence (SQP, augmented Hessian, `--iterations`) from the
measured state, once per variant:

- `as run`: the measured CoM velocity, the program as the MPC built it;
- `v_z xF`: the measured v_z scaled by F (`--sink_factors`, e.g. 0.75,0.5): how much
  of the landing's sink the program can absorb;
- `a_max A`: Eq. (8)'s |c̈| bound (robot.com_acceleration_max) set to A
  (`--acceleration_max`);
- `r_low L`: Eq. (9)'s r_low on the landing stance (the spec's
  first_step_leg_length_min) set to L (`--leg_min`);
- `h_min H`: Eq. (8)'s CoM height bound above the foothold (robot.com_height_min) H
  (`--height_min`);
- `real-time N iterations`: the MPC's own real-time SQP with N iterations at most
  (`--real_time`);
- `mpc F`: scenario.Mpc's boolean options F (comma-separated) turned on at that period
  alone (`--flags`, ';' between variants), converged and with each `--real_time` limit
  (with `--reseed` also warm-started from the plan offset to the measured CoM, as a
  period without a last solution is, instead of the last horizon shifted).

Per variant it prints the status, the largest row violation, the horizon's take-off
velocity (x, z at its first aerial knot) and sink (the least c_z - p_z of the landing
stance), then the multipliers by family (`SqpSolver.last_multipliers`: the sum of |ν|
over the family's rows and the knots of its three largest), with Eq. (8)'s c̈ and ċ
bounds by knot (the bound multipliers of the c̈_z and ċ_x variables).

  PYTHONPATH=$PWD python benchmarks/landing_sink_probe.py --scenario step_transition \
      --duration 2.8 --sink_factors 0.75,0.5 --acceleration_max 25 --leg_min 0.35
  PYTHONPATH=$PWD python benchmarks/landing_sink_probe.py --scenario step_transition \
      --duration 2.78 --probe 2.75 --sink_factors "" --acceleration_max "" --leg_min "" \
      --real_time 6,10 \
      --flags "landing_height_min;landing_height_min,predicted_landing_height_min"
"""

from __future__ import annotations

import dataclasses

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record_with_mpc_solve

from drake_locomotion.reactive import mpc as mpc_module


def _knot(x, col: int) -> int:
    """The CoM knot of the decision variable at `col` (c, ċ or c̈), -1 for the others."""
    n_c, n_v, n_a = x.c.size, x.v.size, x.a.size
    if col < n_c:
        return col // 3
    if col < n_c + n_v:
        return (col - n_c) // 3
    if col < n_c + n_v + n_a:
        return (col - n_c - n_v) // 3
    return -1


def row_labels(form) -> tuple[list, list]:
    """Per row of `form`'s SQP structure (linear, quadratic, generic, box equality rows):
    its family name and its first CoM knot (-1: none)."""
    sqp = form.sqp_solver()
    S = sqp.structure
    family_of = {}
    for family, bindings in form.bindings.items():
        for b in _flatten(bindings):
            family_of[id(b.evaluator())] = family
    names, knots = [], []
    A = S.A_lin.tocsr()
    for binding, sl in zip(S.linear, S._lin_slices):
        family = family_of.get(id(binding.evaluator()), "linear")
        for r in range(sl.start, sl.stop):
            cols = A.indices[A.indptr[r] : A.indptr[r + 1]]
            ks = [_knot(form.x, int(c)) for c in cols]
            ks = [k for k in ks if k >= 0]
            names.append(family)
            knots.append(min(ks) if ks else -1)
    for i, b in enumerate(sqp.quad.bindings):
        ids = sqp.quad.idx[i][sqp.quad.mask[i]]
        ks = [_knot(form.x, int(c)) for c in ids]
        ks = [k for k in ks if k >= 0]
        names.append(family_of.get(id(b.evaluator()), "quadratic"))
        knots.append(min(ks) if ks else -1)
    rest = S.m - len(names)
    names += ["generic/box equality"] * rest
    knots += [-1] * rest
    return names, knots


def _flatten(bindings):
    for b in bindings:
        if isinstance(b, (list, tuple)):
            yield from _flatten(b)
        else:
            yield b


def family_table(form) -> list[str]:
    """Lines: per family the sum of |ν| of the last SQP solve of `form` (its solver's
    `last_multipliers`) and its three largest knots; then Eq. (8)'s bound multipliers on
    c̈_z and ċ_x by knot."""
    nu, zb = getattr(form.sqp_solver(), "last_multipliers", (None, None))
    if nu is None:
        return ["  (no multipliers)"]
    names, knots = row_labels(form)
    out = []
    sums: dict = {}
    for n, k, v in zip(names, knots, np.abs(nu)):
        sums.setdefault(n, []).append((v, k))
    for n, vals in sorted(sums.items(), key=lambda kv: -sum(v for v, _ in kv[1])):
        total = sum(v for v, _ in vals)
        if total < 1e-6:
            continue
        top = sorted(vals, reverse=True)[:3]
        out.append(
            f"  {n}: sum |nu| {total:.3g}; largest "
            + ", ".join(f"knot {k} {v:.3g}" for v, k in top)
        )
    if zb is not None:
        x = form.x
        az = [zb[x.ia(k, 2)] for k in range(x.num_samples)]
        vx = [zb[x.iv(k, 0)] for k in range(x.num_samples + 1)]
        out.append("  bounds c̈_z by knot: " + " ".join(f"{v:+.2g}" for v in az))
        out.append("  bounds ċ_x by knot: " + " ".join(f"{v:+.2g}" for v in vx))
    return out


def horizon_summary(form, z) -> str:
    """The horizon's take-off (v_x, v_z at its first aerial knot), the least c_z - p_z
    over the first stance's knots and the c̈_z of its first three samples."""
    x, spec = form.x, form.spec
    c = z[: x.c.size].reshape(-1, 3)
    v = z[x.c.size : x.c.size + x.v.size].reshape(-1, 3)
    a = z[x.c.size + x.v.size : x.c.size + x.v.size + x.a.size].reshape(-1, 3)
    p = z[x.ip(0, 0) : x.ip(0, 0) + 3 * x.num_steps].reshape(-1, 3)
    sos = np.asarray(spec.schedule.step_of_sample)
    aerial = np.flatnonzero(sos < 0)
    to = "-" if aerial.size == 0 else f"{v[aerial[0], 0]:.2f}, {v[aerial[0], 2]:.2f}"
    first = [k for k, j in x.stance_knots() if j == 0]
    height = min(c[k, 2] - p[0, 2] for k in first) if first else np.nan
    return (
        f"take-off v_x, v_z {to}; least c_z - p_z in the landing stance {height:.3f} m"
        f" (start {c[0, 2] - p[0, 2]:.3f}); c̈_z of samples 0-2 {np.round(a[:3, 2], 1).tolist()}"
        f"\n  step of sample {sos.tolist()}\n  v_x by knot {np.round(v[:, 0], 2).tolist()}"
        f"\n  v_z by knot {np.round(v[:, 2], 2).tolist()}"
        f"\n  footholds x {np.round(p[:, 0], 3).tolist()}"
    )


def variants(args) -> list[tuple[str, dict]]:
    out = [("as run", {})]
    for f in [float(s) for s in args.sink_factors.split(",") if s]:
        out.append((f"v_z x{f}", {"sink": f}))
    for a in [float(s) for s in args.acceleration_max.split(",") if s]:
        out.append((f"a_max {a}", {"robot": {"com_acceleration_max": a}}))
    for h in [float(s) for s in args.height_min.split(",") if s]:
        out.append((f"h_min {h}", {"robot": {"com_height_min": h}}))
    for r in [float(s) for s in args.leg_min.split(",") if s]:
        out.append((f"r_low {r}", {"leg_min": r}))
    for n in [int(s) for s in args.real_time.split(",") if s]:
        out.append((f"real-time {n} iterations", {"real_time": n}))
    for flags in [f for f in args.flags.split(";") if f]:
        on = {name: True for name in flags.split(",")}
        out.append((f"mpc {flags}", {"flags": on}))
        for n in [int(s) for s in args.real_time.split(",") if s]:
            out.append((f"mpc {flags}, real-time {n}", {"flags": on, "real_time": n}))
            if args.reseed:
                seeded = {"flags": on, "real_time": n, "reseed": True}
                out.append((f"mpc {flags}, real-time {n}, plan seed", seeded))
    return out


def probe(args, scenario, plan):
    original, inner_solve = mpc_module.Mpc.solve, mpc_module.solve
    captured, results, touchdown = {}, [], {}

    def capturing(form, *a, **k):
        out = inner_solve(form, *a, **k)
        captured["form"], captured["result"] = form, out
        return out

    def wrapped(self, state, c0, v0, dv, tau, t=0.0, halt=False, solver=None):
        new_state, sol = original(self, state, c0, v0, dv, tau, t=t, halt=halt, solver=solver)
        done = "probe_done" in touchdown
        at = args.probe
        if at is None and not done:
            # The first period after the first touchdown: the first solve in stance
            # after one in a flight of the run's contact schedule.
            if state.sample_in_step == 1 and touchdown.get("seen_flight"):
                at = t
            if not sol.in_stance:
                touchdown["seen_flight"] = True
        if at is None or done or abs(t - at) > 0.5 * self.dt:
            return new_state, sol
        touchdown["probe_done"] = True
        sqp = dataclasses.replace(self.solver.sqp, real_time=False, max_iterations=args.iterations)
        converged = dataclasses.replace(
            self.solver, sqp=dataclasses.replace(sqp, hessian="augmented")
        )
        spec_of = self._spec
        cache = self._cache
        for label, change in variants(args):
            v = np.array(v0, dtype=float)
            if "sink" in change:
                v[2] *= change["sink"]

            def spec(*a, change=change, **k):
                s = spec_of(*a, **k)
                if "robot" in change:
                    s.robot = dataclasses.replace(s.robot, **change["robot"])
                if "leg_min" in change:
                    s.first_step_leg_length_min = change["leg_min"]
                return s

            chosen = converged
            if "real_time" in change:
                rt = dataclasses.replace(self.solver.sqp, max_iterations=change["real_time"])
                chosen = dataclasses.replace(self.solver, sqp=rt)
            self._spec, self._cache = spec, {}
            mpc_module.solve = capturing
            scenario_of = self.scenario
            if "flags" in change:  # scenario.Mpc's boolean options, this period only
                mpc = dataclasses.replace(scenario_of.mpc, **change["flags"])
                self.scenario = dataclasses.replace(scenario_of, mpc=mpc)
            start = state
            if "reseed" in change:  # the warm start from the plan, offset to the measured CoM
                start = dataclasses.replace(state, last=None, iterate=None, last_duals=None)
            try:
                _s, s2 = original(self, start, c0, v, dv, tau, t=t, solver=chosen)
            finally:
                self._spec, self._cache, mpc_module.solve = spec_of, cache, inner_solve
                self.scenario = scenario_of
            form, res = captured["form"], captured["result"]
            results.append((t, label, v, s2, form, res))
        return new_state, sol

    log = record_with_mpc_solve(scenario, plan, args.duration, wrapped)
    return results, log


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 2.8, gains=False)
    parser.add_argument("--probe", type=float, default=None, help="the period's time [s]")
    parser.add_argument("--iterations", type=int, default=100)
    parser.add_argument("--sink_factors", default="0.75,0.5")
    parser.add_argument("--acceleration_max", default="25")
    parser.add_argument("--height_min", default="")
    parser.add_argument("--leg_min", default="0.35")
    parser.add_argument("--real_time", default="", help="real-time iteration limits, e.g. 6,20")
    parser.add_argument(
        "--reseed",
        action="store_true",
        help="also each --flags variant's real-time solves warm-started from the plan",
    )
    parser.add_argument(
        "--flags",
        default="",
        help="scenario.Mpc options turned on at the probed period, ';' between variants, e.g."
        " landing_height_min;landing_height_min,predicted_landing_height_min",
    )
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    results, log = probe(args, scenario, plan)
    print(log["fell"] or f"no fall in {args.duration} s")
    for t, label, v, sol, form, res in results:
        info = res.info
        print(
            f"t {t:.2f} {label} (v {np.round(v, 3).tolist()}): {sol.status};"
            f" largest violation {info.get('max_violation', np.nan):.3g},"
            f" {info.get('iterations')} iterations"
        )
        print("  " + horizon_summary(form, res.z))
        if form.spec.first_step_leg_length_min is not None:
            print(f"  landing r_low {form.spec.first_step_leg_length_min:.3f} m")
        print("\n".join(family_table(form)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
