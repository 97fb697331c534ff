"""The MPC's programs, one per horizon structure (a mixin of `Mpc`): built ahead
(`prebuild`), found by key, their numbers written between solves, and the dual warm
start shifted by one knot."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from drake_locomotion.gait import Schedule, schedule_from_steps
from drake_locomotion.planning.formulation import (
    build_program,
)
from drake_locomotion.planning.heading_rows import write_heading_numbers
from drake_locomotion.planning.problem import ProblemSpec, body_robot
from drake_locomotion.planning.sqp import SqpSolver
from drake_locomotion.reactive.mpc_state import MpcState
from drake_locomotion.reactive.qp_writer import (
    LIFTED_FAMILIES,
    SOFT_FAMILIES,
    UPDATED_FAMILIES,
    _first_stage,
    _flatten,
    _QpWriter,
)
from drake_locomotion.scenario.sqp_options import SqpOptions

# PIQP's initial proximal weight on the MPC's programs with obstacle rows (1e-3
# elsewhere, `qp_solvers._PiqpBackend`): near the end of obstacle_dead_ahead four QPs
# took 51-169 interior-point iterations with 1e-3, 10-11 with 3e-2.
OBSTACLE_DELTA_INIT = 3e-2


class HorizonStructures:
    """Program-cache methods of `Mpc` (its plan, scenario and state)."""

    def prebuild(self, reuse: dict | None = None) -> int:
        """Builds the program (and its QP structure) of every horizon structure the
        plan can visit: each sample of each step, from the first step to a horizon past
        the plan's last one, from the plan's own state there; when the plan's steps
        differ in layout (a gait transition), also with the pairs swapped, as after a
        step the robot repeats (`progress_step`); on a step terrain also with the
        guessed foothold of the step entering the horizon a plan step back
        (`_edge_variants`). A structure found in `reuse` (key to built program) is
        taken from there; failing that, one found there under the same key but other
        headings (a re-plan that turned the heading) is taken over with the new
        headings' numbers written (`_retarget`). Returns how many."""
        todo: dict = {}
        S = len(self.plan.footholds)
        state0 = self.initial_state()
        layouts = {self._step_layout(j)[:4] for j in range(S)}
        swaps = (0, 1) if len(layouts) > 1 else (0,)
        for j, swap in (
            (j, swap) for j in range(S + self.scenario.mpc.horizon_steps + 1) for swap in swaps
        ):
            n_st, n_ae, *_ = self._step_layout(j)
            for s in range(n_st + n_ae):
                k = (
                    int(np.flatnonzero(self.plan.step_of_sample == j)[0])
                    if j < S
                    else self.plan.num_samples
                )
                tau = min(self.plan.duration, (k + s) * self.dt)
                c0, v0, _ = self.plan.sample(tau)
                previous = (
                    self.plan.footholds[j - 1]
                    if 0 < j <= S
                    else (state0.previous_foothold if j == 0 else self.plan.footholds[-1])
                )
                state = replace(
                    state0,
                    step=j + swap,
                    plan_step=j,
                    sample_in_step=s,
                    foothold=self.plan.footholds[min(j, S - 1)].copy(),
                    previous_foothold=np.asarray(previous, dtype=float),
                )
                steps = self._horizon_steps(state)
                fixed = state.foothold if s > 0 else None
                spec = self._spec(
                    state, steps, c0, v0, np.tile(v0, (self.horizon_samples, 1)), tau, fixed
                )
                for variant in (spec, *self._edge_variants(spec)):
                    todo.setdefault(self._key(steps, fixed, variant), variant)
        # Every exact reuse first, so that no program another key takes as it is gets
        # its headings rewritten for a new key.
        spare: dict = {}
        for key, form in (reuse or {}).items():
            if key not in todo:
                spare.setdefault(key[:4], []).append(form)
        for key, spec in todo.items():
            if key not in self._cache and not (reuse and key in reuse):
                form = self._retarget(spare.get(key[:4]), spec)
                if form is not None:
                    self._cache[key] = form
                    continue
            self._prebuild_one(key, spec, reuse)
        return len(self._cache)

    def _retarget(self, spare: list | None, spec: ProblemSpec):
        """A program of `spare` (built for `spec`'s key with other headings) with `spec`'s
        heading numbers written (`heading_rows.write_heading_numbers`) and its QP
        structure's numbers re-read, its QP writer made again; taken out of `spare`.
        None when there is none, or another solver, or the numbers change more than
        the rows' values (`QpStructure.refresh`): the structure is then built (one
        attempt per key: the others of the same layout would be declined alike)."""
        if not spare or self.solver.name != "sqp":
            return None
        form = spare.pop()
        wrote = write_heading_numbers(form, spec)
        if wrote is None or not form.sqp_solver().structure.refresh(wrote):
            return None
        form._qp_writer = _QpWriter(form)
        return form

    def _prebuild_one(self, key, spec: ProblemSpec, reuse: dict | None) -> None:
        """The program of `spec` under `key`, taken from `reuse` or built, unless the
        cache has it."""
        if key not in self._cache and reuse and key in reuse:
            self._cache[key] = reuse[key]
        elif key not in self._cache:
            form = self._build(spec, key)
            if self.solver.name == "sqp":
                # The QP solver objects of this structure set up on its first QP (not
                # solved: a solve from the plan's state cost 4 ms more).
                self._key_codes(self._quad_row_keys(form))
                self._updated_bindings(form)
                form._qp_writer = _QpWriter(form)
                form.sqp_solver().prepare(
                    form.prog.GetInitialGuess(form.decision_variables), self.solver.sqp
                )
                if self.solver.sqp.real_time:
                    template = getattr(form, "_pattern_of", None)
                    form.sqp_solver().prepare_acceptance(
                        self.solver.sqp,
                        _first_stage(form),
                        like=None if template is None else template.sqp_solver(),
                    )
            self._cache[key] = form

    def _edge_variants(self, spec: ProblemSpec) -> list:
        """On a step terrain, `spec` with the guessed foothold of its last step (the
        one entering the horizon) moved to the plan's foothold a step before the
        nearest one, when that puts a foot on another terrain piece than the plan's
        guess does (another key, `_regions`). A robot behind the plan guesses that
        foothold from its reference time (`_spec`), a step back: near the edge, on
        step_transition, 3-4 structures per run were built in control periods (28-40
        ms each), none with this (238 structures against 182). Moving every step's
        guess, or a step ahead too, prebuilt 642 and removed no further build."""
        if self.terrain.kind != "step" or spec.guess_footholds is None:
            return []
        planned = np.asarray(self.plan.footholds, dtype=float)
        guess = np.array(spec.guess_footholds, dtype=float)
        nearest = int(np.argmin(np.linalg.norm(planned[:, :2] - guess[-1, :2], axis=1)))
        guess[-1, :2] = planned[max(nearest - 1, 0), :2]
        guess[:, 2] = self.terrain.height(guess[:, 0], guess[:, 1])
        variant = replace(spec, guess_footholds=guess)
        out = [variant] if self._regions(variant) != self._regions(spec) else []
        seen = {self._regions(spec), *(self._regions(v) for v in out)}
        for base in (spec, *out):
            for v in self._first_step_placements(base):
                if self._regions(v) not in seen:
                    seen.add(self._regions(v))
                    out.append(v)
        for base in list((spec, *out)):
            for v in self._second_straddle(base):
                if self._regions(v) not in seen:
                    seen.add(self._regions(v))
                    out.append(v)
        return out

    def _first_step_placements(self, spec: ProblemSpec) -> list:
        """On a step terrain, `spec` with its fixed first foothold's guess moved to the
        placements next to its own among: both feet below the edge, straddling it, both
        above. Only when it stands within a support line of the edge. The foothold the
        feet stand on is the MPC's own guess of a period before (`step_guess` keeps a
        pair straddling one step more), not the plan's, and its pieces set the support
        line's rise (a number written at build). Without these, step_transition built
        13 structures in control periods after its jump (26-31 ms each)."""
        if spec.fixed_first_foothold is None:
            return []
        t = self.terrain.config
        half = abs(0.5 * float(spec.support_lines[0][0]))
        x0 = float(spec.guess_footholds[0][0])
        if abs(x0 - t.step_x) > half + 2 * t.step_edge_margin:
            return []
        placements = (t.step_x - half - 0.01, t.step_x, t.step_x + half + 0.01)
        now = 0 if x0 < t.step_x - half else (2 if x0 > t.step_x + half else 1)
        out = []
        for x in (placements[i] for i in (now - 1, now + 1) if 0 <= i <= 2):
            guess = np.array(spec.guess_footholds, dtype=float)
            guess[0, 0] = x
            out.append(replace(spec, guess_footholds=guess))
        return out

    def _second_straddle(self, spec: ProblemSpec) -> list:
        """On a step terrain, when the horizon's first pair straddles the edge and the
        second is guessed with both feet above it, `spec` with the second also
        straddling (its guess at the edge). A robot a little behind a walking plan
        guesses the second foothold short of the plan's, so that two pairs in a row
        straddle where the plan has one: step_walk's point-mass loop built 10 structures
        in control periods (36-41 ms each) without this (round 19). Moving the second
        step's guess to every neighbouring placement removed 9 of them too, but doubled
        the prebuild of step_transition (314 -> 620 structures) for none there."""
        guess = spec.guess_footholds
        if guess is None or len(guess) < 2:
            return []
        t = self.terrain.config
        lines = spec.support_lines
        half0 = abs(0.5 * float(lines[0][0]))
        half1 = abs(0.5 * float(lines[min(1, len(lines) - 1)][0]))
        x0, x1 = float(guess[0][0]), float(guess[1][0])
        if abs(x0 - t.step_x) >= half0 or x1 <= t.step_x + half1:
            return []
        moved = np.array(guess, dtype=float)
        moved[1, 0] = t.step_x
        return [replace(spec, guess_footholds=moved)]

    def _build(self, spec: ProblemSpec, key=None):
        """The program of `spec`; with the sqp solver, its SOFT_FAMILIES rows soft.
        With its `key`, the QP structure takes its indices and patterns from the first
        program built of the same pattern (`_pattern`; `QpStructure`'s `like`)."""
        form = build_program(spec)
        if self.solver.name == "sqp":
            templates = self.__dict__.setdefault("_templates", {})
            pattern = None if key is None else _pattern(key)
            template = templates.get(pattern)
            if template is not None:
                form._sqp = SqpSolver(form.prog, like=template.sqp_solver().structure)
                if form._sqp.structure.cloned:
                    form._pattern_of = template
            elif pattern is not None:
                templates[pattern] = form
            soft = list(_flatten([form.bindings.get(f) or [] for f in SOFT_FAMILIES]))
            solver = form.sqp_solver()
            # mpc.soft_step_length: Eq. 10's rows soft and priced (`set_priced_rows`).
            steps = form.bindings.get("step_length_eq10") or []
            steps = list(steps) if self.scenario.mpc.soft_step_length else []
            solver.set_soft_rows(soft + steps)
            solver.set_priced_rows(steps)
            solver.set_lifted_rows(_flatten([form.bindings.get(f) or [] for f in LIFTED_FAMILIES]))
            if soft:
                # Programs with obstacle rows only: the walking programs' QPs stay as
                # they were (with the condensed KKT solver there, a step moved by 1e-8
                # flipped the multibody push_recovery_2x).
                solver.delta_init = OBSTACLE_DELTA_INIT
                solver.condensed_kkt = True
            elif self.scenario.mpc.flight_condensed_kkt and not form.spec.schedule.stance.all():
                solver.condensed_kkt = True  # mpc.flight_condensed_kkt
        return form

    def _kept_horizon_steps(self, state: MpcState) -> list:
        """`_horizon_steps(state)`, kept per clock (step, plan step, sample within the
        step, cuts) until the plan changes (`_set_plan` empties `_horizons`)."""
        key = (state.step, state.plan_step, state.sample_in_step, state.stance_cut, state.next_cut)
        hit = self._horizons.get(key)
        if hit is None:
            hit = self._horizons[key] = tuple(self._horizon_steps(state))
        return list(hit)

    def _schedule_of(self, steps) -> Schedule:
        """`schedule_from_steps(steps, dt)`, one per layout of steps (its arrays read-only):
        a spec's schedule is never changed, and the same object keeps the support lines
        `ProblemSpec.support_lines` computed for it."""
        schedules = self.__dict__.setdefault("_schedules", {})
        key = tuple(steps)
        hit = schedules.get(key)
        if hit is None:
            hit = schedules[key] = schedule_from_steps(steps, self.dt)
            hit.step_of_sample.setflags(write=False)
            hit.last_step_of_sample.setflags(write=False)
        return hit

    def _body_robot(self):
        """`problem.body_robot` of the scenario, made once per scenario (one object, so
        the support lines it keys stay kept, `ProblemSpec.support_lines`)."""
        kept = self.__dict__.get("_robot_of")
        if kept is None or kept[0] is not self.scenario:
            kept = self._robot_of = (self.scenario, body_robot(self.scenario))
        return kept[1]

    def _with_sqp(self, solver, **fields):
        """`solver` (an MpcSolver) with these sqp fields replaced, made once per solver and
        set of fields (the entry keeps `solver` alive, so its id stays)."""
        made = self.__dict__.setdefault("_sqp_variants", {})
        key = (id(solver), tuple(sorted(fields.items())))
        if key not in made:
            made[key] = (solver, replace(solver, sqp=replace(solver.sqp, **fields)))
        return made[key][1]

    def _without_elastic_start(self, solver, carry: int = 0):
        """`solver` with sqp.elastic_start off; a flight horizon's elastic iterate is not
        carried either (`real_time_elastic_carry`: with it multibody jump_slope fell, 71 cm
        short; `carry`, from mpc.flight_elastic_carry, keeps it), nor is its hard QP capped
        (`real_time_hard_qp_iterations`: with the cap multibody jump_slope ended 6.3-7.7
        cm off, 2.0 without)."""
        return self._with_sqp(
            solver,
            elastic_start=False,
            real_time_elastic_carry=int(carry),
            real_time_hard_qp_iterations=SqpOptions.real_time_hard_qp_iterations,
        )

    def _without_carry(self, solver):
        """`solver` without the elastic carry's options (the solve after a failed period
        with `real_time_elastic_carry_after_failure` false)."""
        return self._with_sqp(
            solver,
            real_time_elastic_carry=0,
            real_time_elastic_proximal=0.0,
            real_time_elastic_exit_step=False,
            real_time_elastic_predict=0.0,
        )

    def _write(self, form, spec: ProblemSpec) -> bool:
        """The period's numbers straight into the sqp solver's QP structure
        (`_QpWriter`); False when the slow path (`update_program`) must run: another
        solver, a height map (its friction rows follow the footholds), a new heading."""
        if self.solver.name != "sqp" or self.terrain.kind == "height_map":
            return False
        writer = getattr(form, "_qp_writer", None)
        if writer is None or writer.structure is not form.sqp_solver().structure:
            writer = form._qp_writer = _QpWriter(form)
        if writer.write(form, spec):
            return True
        form._qp_writer = None  # built again from the program update_program now writes
        return False

    def _updated_bindings(self, form) -> list:
        """The bindings `update_program` writes, cached on the form."""
        bindings = getattr(form, "_updated_bindings", None)
        if bindings is None:
            height_map = self.terrain.kind == "height_map"
            families = UPDATED_FAMILIES + (("friction",) if height_map else ())
            bindings = list(_flatten(form.bindings[f] for f in families))
            form._updated_bindings = bindings
        return bindings

    def _quad_row_keys(self, form) -> list:
        """Per quadratic row of `form` (SqpSolver order): (family, knot, ordinal), the
        knot being the first CoM knot the row involves (None for rows on footholds
        alone), cached on the form."""
        keys = getattr(form, "_quad_row_keys", None)
        template = getattr(form, "_pattern_of", None)
        if keys is None and template is not None:
            # The same rows of the same families in the same order as its template's.
            keys = form._quad_row_keys = self._quad_row_keys(template)
        if keys is None:
            # Evaluators are matched by identity: the wrappers are kept alive in
            # `alive` while the map is in use, so that pybind11 hands out the same
            # Python object (and id) for each (a temporary's id may be reused).
            alive, family_of = [], {}
            for family, bindings in form.bindings.items():
                for b in _flatten(bindings):
                    e = b.evaluator()
                    alive.append(e)
                    family_of[id(e)] = family
            c_end = form.x.c.size
            count: dict = {}
            keys = []
            quad = form.sqp_solver().quad
            for i, b in enumerate(quad.bindings):
                ids = quad.idx[i][quad.mask[i]]
                on_c = ids[ids < c_end]
                knot = int(on_c.min()) // 3 if on_c.size else None
                family = family_of.get(id(b.evaluator()), "")
                ordinal = count.get((family, knot), 0)
                count[(family, knot)] = ordinal + 1
                keys.append((family, knot, ordinal))
            form._quad_row_keys = keys
        return keys

    def _shifted_multipliers(self, form, state: MpcState):
        """The quadratic rows' multipliers of the last solve, shifted by one period
        (the row at knot k now was at knot k + 1 then), zero where there is none."""
        memory = state.last_duals
        if self.solver.name != "sqp" or memory is None:
            return None
        before, values = memory
        # Per row of `form`, the row of the last solve's form it was (-1: none), cached
        # on the form per predecessor (the entry keeps `before` alive, so its id stays).
        maps = getattr(form, "_dual_maps", None)
        if maps is None:
            maps = form._dual_maps = {}
        entry = maps.get(id(before))
        if entry is None:
            # Row keys (family, knot, ordinal) as integers: this form's, one knot on,
            # looked up among the last form's.
            old_codes, order, old_sorted = self._key_codes(before, ordered=True)
            new_codes, shift = self._key_codes(self._quad_row_keys(form), shifted=True)
            new_codes = new_codes + shift
            at = np.minimum(np.searchsorted(old_sorted, new_codes), max(len(order) - 1, 0))
            index = np.full(len(new_codes), -1, dtype=np.int64)
            if len(order):
                hit = old_codes[order[at]] == new_codes
                index[hit] = order[at[hit]]
                if self.scenario.mpc.flight_warm_start and not form.spec.schedule.stance.all():
                    # A row with none one knot on: the one at its knot (`flight_guess`).
                    held = new_codes - shift
                    at = np.minimum(np.searchsorted(old_sorted, held), len(order) - 1)
                    hit = (index < 0) & (old_codes[order[at]] == held)
                    index[hit] = order[at[hit]]
            entry = maps[id(before)] = (before, index)
        index = entry[1]
        out = np.zeros(len(index))
        found = index >= 0
        out[found] = np.asarray(values)[index[found]]
        return out

    def _key_codes(self, keys, shifted: bool = False, ordered: bool = False):
        """`_quad_row_keys`' keys as integers, cached per list (kept alive in the
        cache, so its id stays its own; computed at the prebuild): family number · 2^40
        + (knot + 1, 0 for none) · 2^20 + ordinal; with `shifted`, also what moves each
        code one knot on (2^20 where the row has a knot, else 0); with `ordered`, also
        their stable sort order and the codes in it."""
        cache = self.__dict__.setdefault("_codes", {})
        hit = cache.get(id(keys))
        if hit is None:
            families = self.__dict__.setdefault("_families", {})
            fam = np.array([families.setdefault(f, len(families)) for f, _k, _r in keys], np.int64)
            knot = np.array([0 if k is None else k + 1 for _f, k, _r in keys], np.int64)
            ordinal = np.array([r for _f, _k, r in keys], np.int64)
            codes = (fam << 40) + (knot << 20) + ordinal
            order = np.argsort(codes, kind="stable")
            shift = np.where(knot > 0, 1 << 20, 0)
            hit = cache[id(keys)] = (keys, codes, shift, order, codes[order])
        if ordered:
            return hit[1], hit[3], hit[4]
        return (hit[1], hit[2]) if shifted else hit[1]

    def _key(self, steps, fixed, spec):
        """What a program's structure and its build-time numbers depend on: the steps'
        layout, the optional parts, the terrain regions and the headings (written at
        build only: `_QpWriter` and `update_program` keep them). The take-off rows' reach
        (`planner.takeoff_rows.in_mpc`) is not part of it: `_QpWriter` writes it."""
        return (
            tuple(steps),
            fixed is not None,
            spec.previous_foothold is not None,
            self._regions(spec),
            tuple(float(h) for h in spec.headings),
        )


def _pattern(key) -> tuple:
    """The part of a structure's key (`HorizonStructures._key`) its QP's sparsity
    depends on: the steps' layout without their pair of feet, the optional parts and the
    terrain regions; not the pairs or the headings, which change only numbers (their
    support lines). On jump_slope 110 keys are 55 patterns, on step_transition 314 are
    157."""
    steps, fixed, previous, regions, _headings = key
    return tuple(step[:4] for step in steps), fixed, previous, regions
