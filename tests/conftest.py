"""Shared, expensive fixtures: the solved plans that several tests read.

Each solve runs at most once per session; tests that perturb a plan copy its arrays
first (see `helpers.copy_plan`), so a fixture's plan is never edited.
"""

from __future__ import annotations

import pytest
from helpers import WALK_FLAT

from drake_locomotion.planning.long_term import LongTermResult, plan_long_term
from drake_locomotion.scenario import load_scenario


@pytest.fixture(scope="session")
def walk_flat_solves():
    """walk_flat solved with a given solver name, each solver at most once."""
    cache: dict[str, LongTermResult] = {}

    def get(solver_name: str) -> LongTermResult:
        if solver_name not in cache:
            scenario = load_scenario(WALK_FLAT, solver_name=solver_name)
            cache[solver_name] = plan_long_term(scenario, name="walk_flat")
        return cache[solver_name]

    return get


@pytest.fixture(scope="session")
def walk_flat_sqp(walk_flat_solves) -> LongTermResult:
    """walk_flat (the paper's Fig. 7) solved with this package's SQP (~0.2 s)."""
    return walk_flat_solves("sqp")


@pytest.fixture(scope="session")
def flying_trot_sqp() -> LongTermResult:
    """A short flying trot (Table 1: stance 0.4 s, flight 0.3 s) with aerial intervals."""
    scenario = load_scenario(
        scenario_text=(
            "{gait: {segments: [{kind: flying_trot, steps: 4, stance_duration: 0.4,"
            " aerial_duration: 0.3}]}, task: {target: [1.0, 0.0]}}"
        )
    )
    return plan_long_term(scenario, name="flying_trot")


@pytest.fixture(scope="session")
def _session_meshcat():
    """One Meshcat server for the whole session (bound to localhost, Drake's default).

    Each Meshcat starts a server thread, and one destroyed by the garbage collector while a
    visualizer still refers to it can abort the process (drake#22028); a single instance
    that lives until exit is never destroyed mid-session.
    """
    from pydrake.geometry import Meshcat

    return Meshcat()


@pytest.fixture
def meshcat(_session_meshcat):
    """The session's Meshcat, emptied: no paths, no recording, no controls."""
    _session_meshcat.Delete()
    _session_meshcat.DeleteRecording()
    _session_meshcat.DeleteAddedControls()
    return _session_meshcat
