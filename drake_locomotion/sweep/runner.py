"""Runs a sweep's cases on dask.distributed and streams their rows to the results file.

    cases --client.submit(evaluate_case)--> workers: load the case's scenario, plan
    long-term (cached per worker process), run the closed loop (`run_case`) under a
    wall-clock watchdog --as_completed--> ResultsFile.append, progress bar

The cluster is a LocalCluster on this machine by default (one single-threaded worker
process per core, scheduler and workers on 127.0.0.1, no dashboard; the scheduler's
HTTP health route on a free port of 127.0.0.1), or any running
scheduler given by its address. A case that raises, exceeds `case_timeout` or loses
its worker gets a row with its status and error, and the sweep goes on.

Every case's outcome is what running it alone gives: the long-term plan of a case
depends only on the scenario's planning inputs, so a worker keeps the plans it made
(keyed by those inputs) and hands each run a deep copy; the run itself starts from
fresh systems.
"""

from __future__ import annotations

import collections
import copy
import ctypes
import logging
import os
import socket
import sys
import threading
import time
import traceback
from dataclasses import dataclass

from drake_locomotion.planning.long_term import plan_long_term
from drake_locomotion.scenario import Scenario

# The simulation wing, imported here and not inside a case: an import interrupted by a
# case's timeout would leave a half-initialized module behind in the worker.
from drake_locomotion.simulation import run
from drake_locomotion.sweep.cases import Case
from drake_locomotion.sweep.results import ResultsFile, make_row

# Number of long-term plans a worker process keeps [-].
PLAN_CACHE_SIZE = 8
# Summary figures that measure the computer, not the robot: they differ from run to run.
TIMING_SUMMARY_KEYS = frozenset(
    ("mpc_solve_time_median_s", "mpc_solve_time_p95_s", "mpc_solve_time_max_s", "realtime_factor")
)


def run_case(scenario: Scenario, plan) -> dict:
    """The closed-loop run of one case, from its long-term `plan`: the run summary
    (apps/simulate.py's --summary_json), its termination and simulated time. This is
    the sweep's one call into the simulation."""
    result = run(scenario, plan, progress=False)
    return {
        "summary": result.summary(),
        "termination": result.termination,
        "sim_time_s": result.sim_time_s,
    }


def deterministic_summary(summary: dict) -> dict:
    """The summary without its timing figures: equal, bit for bit, between two runs of
    one scenario."""
    return {k: v for k, v in summary.items() if k not in TIMING_SUMMARY_KEYS}


def planning_inputs(scenario: Scenario) -> str:
    """Everything the long-term plan of `scenario` depends on, as text (every float in
    full): two scenarios with equal texts have equal plans."""
    s = scenario
    return repr((s.robot, s.gait, s.terrain, s.obstacles, s.task, s.costs, s.solver, s.planner))


class _PlanCache:
    """The long-term plans a worker process made, least recently used first out."""

    def __init__(self, size: int) -> None:
        self._size = size
        self._plans: collections.OrderedDict = collections.OrderedDict()

    def plan(self, scenario: Scenario):
        """(plan or None when planning failed, whether it came from the cache); the plan
        is a copy, which the run may change."""
        key = planning_inputs(scenario)
        cached = key in self._plans
        if cached:
            self._plans.move_to_end(key)
        else:
            result = plan_long_term(scenario)
            self._plans[key] = result.plan if result.success else None
            while len(self._plans) > self._size:
                self._plans.popitem(last=False)
        plan = self._plans[key]
        return (copy.deepcopy(plan) if plan is not None else None), cached


# One per worker process (a Dask task runs in the worker's process, which outlives it).
_PLANS = _PlanCache(PLAN_CACHE_SIZE)


class CaseTimeout(BaseException):
    """Raised in a case's thread when it exceeds its time (a BaseException, so that the
    run's own `except Exception` does not swallow it)."""


def call_with_timeout(fn, timeout: float):
    """fn() in this thread, or CaseTimeout after `timeout` [s] of wall time.

    A watchdog thread raises CaseTimeout in this thread (the interpreter delivers it at
    the next Python instruction: the closed loop runs Python at every control period,
    so a case stuck for long inside one C++ call stops when that call returns). Code
    between may turn it into another exception (pybind11 does, as ImportError, inside
    a module's initialization): whatever fn raises once the time is over is
    re-raised as CaseTimeout."""
    thread_id = threading.get_ident()
    lock = threading.Lock()
    state = {"finished": False, "expired": False}

    def expire() -> None:
        with lock:
            if not state["finished"]:
                state["expired"] = True
                ctypes.pythonapi.PyThreadState_SetAsyncExc(
                    ctypes.c_ulong(thread_id), ctypes.py_object(CaseTimeout)
                )

    timer = threading.Timer(timeout, expire)
    timer.daemon = True
    timer.start()
    try:
        try:
            return fn()
        finally:
            with lock:
                state["finished"] = True
            timer.cancel()
    except BaseException as e:
        if state["expired"] and not isinstance(e, CaseTimeout):
            raise CaseTimeout(_error_line(e)) from e
        raise


def _error_line(e: BaseException) -> str:
    """type: message (at file:line), on one line."""
    message = " ".join(str(e).split()) or "(no message)"
    frames = traceback.extract_tb(e.__traceback__)
    where = f" (at {os.path.basename(frames[-1].filename)}:{frames[-1].lineno})" if frames else ""
    return f"{type(e).__name__}: {message}{where}"


def evaluate_case(case: Case, timeout: float) -> dict:
    """Runs one case (the Dask task): its outcome, never an exception for a case that
    fails (status ok / plan_failed / error / timeout, see results.CASE_STATUSES)."""
    logging.getLogger("drake").setLevel(logging.WARNING)
    outcome = {"worker": f"{socket.gethostname()}:{os.getpid()}", "error": ""}
    start = time.perf_counter()

    def body():
        scenario = case.load()
        plan, outcome["plan_cached"] = _PLANS.plan(scenario)
        if plan is None:
            return {"status": "plan_failed", "error": "the long-term plan failed"}
        return {"status": "ok", **run_case(scenario, plan)}

    try:
        try:
            outcome.update(call_with_timeout(body, timeout))
        finally:
            outcome["wall_time_s"] = time.perf_counter() - start
    except CaseTimeout:
        outcome.update(status="timeout", error=f"exceeded case_timeout {timeout:g} s")
    except Exception as e:  # noqa: BLE001 - a crashing case is recorded, the sweep goes on
        outcome.update(status="error", error=_error_line(e))
    return outcome


# ----------------------------------------------------------------------------------
# The cluster and the sweep.


def open_client(scheduler: str | None = None, workers: int | None = None):
    """A dask.distributed Client: on the scheduler at `scheduler` (an address such as
    tcp://scheduler-host:8786), or on a new LocalCluster of `workers` (default: the number of
    cores) single-threaded worker processes, listening on 127.0.0.1 only, without a
    dashboard. A worker that dies running a case is not given another case in its
    place: the case is recorded as lost."""
    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        return Client(scheduler)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            scheduler_port=0,
            # No dashboard; the scheduler's own HTTP routes (health, metrics) still
            # listen, on a free port of 127.0.0.1 (None would mean :8787).
            dashboard_address="127.0.0.1:0",
            worker_dashboard_address=None,
            scheduler_kwargs={"dashboard": False},
        )
    client = Client(cluster)
    client.owns_cluster = True
    return client


def close_client(client) -> None:
    """Closes the client and the LocalCluster it started."""
    cluster = client.cluster if getattr(client, "owns_cluster", False) else None
    client.close()
    if cluster is not None:
        cluster.close()


class ProgressBar:
    """A one-line text bar on stderr: cases done, their outcomes, rate and time left."""

    def __init__(self, total: int, enabled: bool = True) -> None:
        self.total, self.enabled = total, enabled
        self.counts: collections.Counter = collections.Counter()
        self.start = time.perf_counter()

    def update(self, row: dict) -> None:
        self.counts[
            "success" if row["success"] else row["status"] if row["status"] != "ok" else "failed"
        ] += 1
        if not self.enabled:
            return
        done = sum(self.counts.values())
        elapsed = time.perf_counter() - self.start
        rate = done / elapsed * 60.0 if elapsed > 0 else 0.0
        left = (self.total - done) / rate if rate > 0 else float("nan")
        filled = int(30 * done / max(self.total, 1))
        counts = " ".join(f"{k} {v}" for k, v in sorted(self.counts.items()))
        sys.stderr.write(
            f"\r[{'#' * filled}{'.' * (30 - filled)}] {done}/{self.total} cases"
            f"  {counts}  {rate:.1f}/min  {left:.1f} min left "
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


@dataclass
class SweepRun:
    """What one invocation of `run_sweep` did."""

    # The rows it appended, in the order the cases finished.
    rows: list
    # Wall time from the first submission to the last row [s].
    wall_time_s: float
    # Worker threads of the cluster when the sweep started [-].
    workers: int


def run_sweep(
    cases: list[Case],
    results: ResultsFile,
    client,
    *,
    timeout: float,
    progress: bool = True,
) -> SweepRun:
    """Runs `cases` on `client`'s cluster, appending each one's row to `results` as it
    finishes (see the module docstring). The caller leaves out the finished cases."""
    from distributed import as_completed

    workers = sum(client.nthreads().values())
    bar = ProgressBar(len(cases), progress)
    start = time.perf_counter()
    futures = {
        client.submit(
            evaluate_case,
            case,
            timeout,
            pure=False,
            key=f"{case.case_id}-{case.key}-{os.urandom(4).hex()}",
        ): case
        for case in cases
    }
    rows = []
    try:
        for future, value in as_completed(futures, with_results=True, raise_errors=False):
            case = futures.pop(future)
            if future.status != "finished":
                # The task did not return (its worker died, or it was cancelled):
                # `value` is the exception, or (type, exception, traceback).
                error = value[1] if isinstance(value, tuple) else value
                value = {"status": "lost", "error": _error_line(error)}
            row = make_row(case, value)
            results.append(row)
            rows.append(row)
            bar.update(row)
    finally:
        bar.close()
        if futures:
            client.cancel(list(futures))
    return SweepRun(rows, time.perf_counter() - start, workers)
