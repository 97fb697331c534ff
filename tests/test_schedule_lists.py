"""`control.horizon.schedule_lists`: the per-tick tables the whole-body controller reads
are the HorizonSchedule's, the stance runs' ends found by walking the schedule."""

from __future__ import annotations

import numpy as np

from drake_locomotion.control.horizon import HorizonSchedule, schedule_lists


def _schedule(stance: np.ndarray) -> HorizonSchedule:
    n = len(stance)
    next_stance = np.full((n, 4), -1, dtype=int)
    nxt = np.full(4, -1, dtype=int)
    for k in range(n - 1, -1, -1):
        nxt = np.where(stance[k], k, nxt)
        next_stance[k] = nxt
    zeros = np.zeros((n + 1, 3))
    return HorizonSchedule(
        t0=0.0,
        dt=0.05,
        n=n,
        stance=stance,
        heading=np.zeros(n),
        next_stance=next_stance,
        foot=np.zeros((n, 4, 3)),
        final_foot=np.zeros((4, 3)),
        t_end=0.05 * n,
        com_position=zeros,
        com_velocity=zeros,
        com_acceleration=zeros[:-1],
    )


def test_run_end_is_the_last_sample_of_each_stance():
    rng = np.random.default_rng(3)
    stance = rng.random((23, 4)) < 0.6
    stance[7:9] = False  # a flight
    info = _schedule(stance)
    lists = schedule_lists(info, np.arange(23))
    for k in range(info.n):
        assert lists.any_stance[k] == bool(stance[k].any())
        assert lists.next_stance[k] == info.next_stance[k].tolist()
        for leg in range(4):
            if not stance[k, leg]:
                assert lists.run_end[k][leg] == -1
                continue
            k1 = k
            while k1 + 1 < info.n and stance[k1 + 1, leg]:
                k1 += 1
            assert lists.run_end[k][leg] == k1
    assert lists.step_of_sample == list(range(23))
