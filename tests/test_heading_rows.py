"""A program moved to other headings (`heading_rows.write_heading_numbers`) is the
program built for them: every binding's numbers, the QP structure's numbers and its
first QP equal a rebuild's to the bit; the families it leaves alone do not depend on the
headings; a re-plan that turns the heading takes its structures over this way."""

import copy
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pydrake.solvers import (
    BoundingBoxConstraint,
    LinearConstraint,
    LinearCost,
    LinearEqualityConstraint,
    QuadraticConstraint,
    QuadraticCost,
)

from drake_locomotion.planning.formulation import build_program, flatten_bindings
from drake_locomotion.planning.heading_rows import (
    HEADING_COSTS,
    HEADING_FAMILIES,
    write_heading_numbers,
)
from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.planning.qp_structure import QpStructure
from drake_locomotion.reactive.mpc import Mpc
from drake_locomotion.reactive.mpc_structures import HorizonStructures
from drake_locomotion.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
TURN = 0.032  # big_push's re-plan turns the heading by -0.032 rad


def _numbers(binding) -> list:
    e = binding.evaluator()
    if isinstance(e, (LinearConstraint, LinearEqualityConstraint)):
        A = e.get_sparse_A()
        return [A.indices, A.indptr, A.data, e.lower_bound(), e.upper_bound()]
    if isinstance(e, BoundingBoxConstraint):
        return [e.lower_bound(), e.upper_bound()]
    if isinstance(e, QuadraticConstraint):
        return [e.Q(), e.b(), e.lower_bound(), e.upper_bound()]
    if isinstance(e, QuadraticCost):
        return [e.Q(), e.b(), np.array([e.c()])]
    if isinstance(e, LinearCost):
        return [e.a(), np.array([e.b()])]
    raise TypeError(type(e).__name__)


def _differing_families(a, b) -> set:
    """The families of programs `a`, `b` (built by the same calls) whose bindings'
    numbers or counts differ."""
    out = set()
    for family in a.bindings:
        x = list(flatten_bindings(a.bindings[family]))
        y = list(flatten_bindings(b.bindings[family]))
        if len(x) != len(y) or any(
            u.shape != v.shape or not np.array_equal(u, v)
            for bx, by in zip(x, y)
            for u, v in zip(_numbers(bx), _numbers(by))
        ):
            out.add(family)
    return out


def _quadratic_bounds_differ(a, b) -> bool:
    return any(
        isinstance(x.evaluator(), QuadraticConstraint)
        and not (
            np.array_equal(x.evaluator().lower_bound(), y.evaluator().lower_bound())
            and np.array_equal(x.evaluator().upper_bound(), y.evaluator().upper_bound())
        )
        for family in HEADING_FAMILIES
        for x, y in zip(flatten_bindings(a.bindings[family]), flatten_bindings(b.bindings[family]))
    )


def _prebuilt_specs(name: str, count: int) -> list:
    """`count` of the specs the MPC of scenario `name` prebuilds, spread over them."""
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    plan = plan_long_term(scenario).plan
    specs = []
    original = HorizonStructures._prebuild_one

    def capture(self, key, spec, reuse):
        specs.append(spec)

    HorizonStructures._prebuild_one = capture
    try:
        Mpc(scenario, plan)
    finally:
        HorizonStructures._prebuild_one = original
    return specs[:: max(1, len(specs) // count)][:count]


def _first_qp(structure: QpStructure, z: np.ndarray) -> list:
    g, jac, grads, _G = structure.evaluate(z)
    lb, ub = structure._row_bounds()
    return [structure.P.toarray(), structure.q, g, *jac, lb, ub, structure.xl, structure.xu]


@pytest.mark.parametrize(
    "name", ["big_push", "step_transition", "obstacle_dead_ahead", "jump_slope"]
)
def test_the_written_program_is_the_rebuilt_one(name):
    """Specs the MPC prebuilds (flat, step, obstacle and sloped flying-trot programs),
    turned by TURN: the program built for the old headings with the new ones written
    has every binding's numbers, its QP structure (re-read with `refresh`) the numbers
    and first QP at the guess, of the program built for the new headings; and the
    families `write_heading_numbers` leaves alone are the same under either heading.
    Where a quadratic row's bounds change (the obstacle rows), nothing is written."""
    for spec in _prebuilt_specs(name, 3):
        turned = replace(spec, headings=np.asarray(spec.headings) - TURN)
        form, rebuilt = build_program(spec), build_program(turned)
        assert _differing_families(form, rebuilt) <= set(HEADING_FAMILIES + HEADING_COSTS)
        assert _differing_families(form, rebuilt)  # the turn changes some numbers
        structure = QpStructure(form.prog)
        wrote = write_heading_numbers(form, turned)
        if _quadratic_bounds_differ(form, rebuilt):
            # No setter for them in pydrake (the obstacle rows): declined, untouched.
            assert wrote is None and form.spec is spec
            assert _differing_families(form, build_program(spec)) == set()
            continue
        assert wrote is not None and form.spec is turned
        assert _differing_families(form, rebuilt) == set()
        assert structure.refresh(wrote)
        z = rebuilt.prog.GetInitialGuess(rebuilt.decision_variables)
        np.testing.assert_array_equal(form.prog.GetInitialGuess(form.decision_variables), z)
        fresh = QpStructure(rebuilt.prog)
        for mine, theirs in zip(_first_qp(structure, z), _first_qp(fresh, z)):
            np.testing.assert_array_equal(mine, theirs)


def test_another_structure_is_not_written():
    """A spec of another structure (jump_slope: a horizon with a flight where the
    program's has none, so fewer stance samples and rows): None, and the program keeps
    its spec and numbers."""
    specs = _prebuilt_specs("jump_slope", 1000)
    first = specs[0]
    other = next(s for s in specs if s.schedule.stance.sum() != first.schedule.stance.sum())
    form = build_program(first)
    before = build_program(first)
    other = replace(other, headings=np.asarray(other.headings) - TURN)
    assert write_heading_numbers(form, other) is None
    assert form.spec is first
    assert _differing_families(form, before) == set()


def test_a_replan_that_turns_the_heading_takes_the_structures_over():
    """walk_flat's MPC, re-planned with every heading turned by 0.1 rad: every
    structure is an old program with the new headings written, and each equals the one
    an MPC built from the turned plan has under the same key (first QP at its guess)."""
    scenario = load_scenario(SCENARIOS / "walk_flat.yaml")
    plan = plan_long_term(scenario).plan
    mpc = Mpc(scenario, plan)
    before = list(mpc._cache.values())
    turned = copy.deepcopy(plan)
    turned.headings = plan.headings + 0.1
    mpc.reset(turned)
    built = Mpc(scenario, turned)
    assert mpc._cache.keys() == built._cache.keys()
    assert {id(f) for f in mpc._cache.values()} == {id(f) for f in before}
    for key, form in mpc._cache.items():
        other = built._cache[key]
        np.testing.assert_array_equal(form.spec.headings, other.spec.headings)
        assert form._qp_writer.structure is form.sqp_solver().structure
        z = other.prog.GetInitialGuess(other.decision_variables)
        np.testing.assert_array_equal(form.prog.GetInitialGuess(form.decision_variables), z)
        mine = _first_qp(form.sqp_solver().structure, z)
        for a, b in zip(mine, _first_qp(other.sqp_solver().structure, z)):
            np.testing.assert_array_equal(a, b)
