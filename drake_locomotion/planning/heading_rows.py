"""A built program moved to other step headings ψ_j without rebuilding it.

The headings enter a program only through the numbers of a few families: the heading
frames of the friction pyramid, of Eq. (10)'s step-length rows and of Eq. (12)'s CoP
box, the support lines r_trot (fixed per step by the heading) of Eq. (13)'s rows, of the
support line's rise and of Eq. (15)'s pairs of feet, the obstacle rows Eq. (16-17) and
the torso's (the torso box turns with the heading), the heading-frame weights of
Eq. (4) and the lateral axis of its capture extension (with its dead band's rows).
`write_heading_numbers` builds those families alone for the new spec on a
scratch program of the same variables and copies their numbers into the built program's
bindings; every other family's numbers do not depend on the headings
(`tests/test_heading_rows.py` checks both on the reactive scenarios' programs: the
written program equals a rebuilt one binding for binding).

After a re-plan whose heading differs by a few hundredths of a radian (big_push: -0.032
rad) the MPC takes its old programs over this way instead of building every structure
again (`HorizonStructures.prebuild`).
"""

from __future__ import annotations

import numpy as np
from pydrake.solvers import (
    BoundingBoxConstraint,
    LinearConstraint,
    LinearCost,
    LinearEqualityConstraint,
    MathematicalProgram,
    QuadraticConstraint,
    QuadraticCost,
)

from drake_locomotion.planning.formulation import (
    CONSTRAINT_FAMILIES,
    COST_TERMS,
    Formulation,
    _new_variables,
    flatten_bindings,
    initial_guess,
)
from drake_locomotion.planning.problem import ProblemSpec

# The families whose numbers depend on the headings (the module docstring); the
# obstacle and torso rows first: their bounds or count move with the heading (a program
# with them is declined), so a decline builds nothing else.
HEADING_FAMILIES = (
    "obstacles_eq16_17",
    "torso_obstacles_eq16",
    "friction",
    "step_length_eq10",
    "support_line_rise",
    "cop_box_eq12",
    "support_line_eq13",
    "terrain_eq15",
)
HEADING_COSTS = ("velocity_eq4", "acceleration_eq4", "capture_eq4")

# The evaluator kinds `_copy_numbers` writes (a generic row, the height map's, is not).
_KINDS = (
    LinearEqualityConstraint,
    LinearConstraint,
    BoundingBoxConstraint,
    QuadraticConstraint,
    QuadraticCost,
    LinearCost,
)


def write_heading_numbers(form: Formulation, spec: ProblemSpec) -> list | None:
    """Writes the heading-dependent numbers of `spec` (the families of HEADING_FAMILIES
    and HEADING_COSTS: friction, Eq. 4, 10, 12, 13, 15, 16-17) into `form`'s program
    and sets `form.spec` to `spec` and the program's initial guess to `spec`'s, as
    `formulation.build_program(spec)` would have built them. `spec` must differ from
    `form.spec` in its headings and per-period numbers only (the same schedule, terrain
    regions, obstacles and optional parts: the MPC's structure key without the
    headings). Returns the bindings written (for `QpStructure.refresh`), or None, with
    nothing written, when the new spec's bindings of these families differ from the
    program's in kind, count or size, or a quadratic row's bounds differ (pydrake has
    no setter for them): the caller then builds. The scratch program's variables are
    created by the same calls as the program's, so its bindings' variable indices are
    the program's (the test compares the QP structures)."""
    scratch = MathematicalProgram()
    x = _new_variables(scratch, spec)
    if scratch.num_vars() != form.prog.num_vars():
        return None
    pairs = []
    adders = [(f, CONSTRAINT_FAMILIES[f]) for f in HEADING_FAMILIES]
    adders += [(f, COST_TERMS[f]) for f in HEADING_COSTS]
    for family, add in adders:
        old = list(flatten_bindings(form.bindings.get(family) or []))
        new = list(flatten_bindings(add(scratch, x, spec) or []))
        if len(old) != len(new):
            return None
        for b_old, b_new in zip(old, new):
            e_old, e_new = b_old.evaluator(), b_new.evaluator()
            kind = type(e_new)
            if (
                kind is not type(e_old)
                or kind not in _KINDS
                or e_old.num_vars() != e_new.num_vars()
                or e_old.num_outputs() != e_new.num_outputs()
            ):
                return None
            if kind is QuadraticConstraint and not (
                np.array_equal(e_old.lower_bound(), e_new.lower_bound())
                and np.array_equal(e_old.upper_bound(), e_new.upper_bound())
            ):
                return None  # pydrake writes no bounds of a QuadraticConstraint
            pairs.append((b_old, b_new))
    for b_old, b_new in pairs:
        _copy_numbers(b_old.evaluator(), b_new.evaluator())
    form.spec = spec
    form.prog.SetInitialGuessForAllVariables(initial_guess(form))
    return [b for b, _ in pairs]


def _copy_numbers(old, new) -> None:
    """The coefficients and bounds of evaluator `new` written into `old` (same kind)."""
    if isinstance(new, LinearEqualityConstraint):
        old.UpdateCoefficients(new.get_sparse_A(), new.upper_bound())
    elif isinstance(new, LinearConstraint):
        old.UpdateCoefficients(new.get_sparse_A(), new.lower_bound(), new.upper_bound())
    elif isinstance(new, BoundingBoxConstraint):
        old.set_bounds(new.lower_bound(), new.upper_bound())
    elif isinstance(new, QuadraticConstraint):
        old.UpdateCoefficients(new.Q(), new.b(), new.hessian_type())  # bounds: equal
    elif isinstance(new, QuadraticCost):
        old.UpdateCoefficients(new.Q(), new.b(), new.c(), new.is_convex())
    elif isinstance(new, LinearCost):
        old.UpdateCoefficients(new.a(), new.b())
    else:
        raise TypeError(f"write_heading_numbers: no copy of a {type(new).__name__}")
