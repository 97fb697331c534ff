"""The whole-body controller's pure math (drake_locomotion.control): the force split
over the stance feet and the horizon's contact schedule."""

from __future__ import annotations

import numpy as np

from drake_locomotion.control.force_distribution import (
    area_weights,
    friction_clip,
    line_weights,
    moment_difference,
    onto_support_line_plane_eq13,
    split_net_force,
)
from drake_locomotion.control.horizon import horizon_schedule
from drake_locomotion.scenario import Robot

# Four contact points of a standing quadruped [m], and its CoM [m].
FEET = np.array([[0.3, 0.15, 0.0], [0.3, -0.15, 0.0], [-0.3, 0.15, 0.0], [-0.3, -0.15, 0.0]])
COM = np.array([0.02, -0.01, 0.46])


def test_moment_difference_is_zero_sum_and_carries_the_moment():
    M = np.array([3.0, -5.0, 2.0])
    df = moment_difference(FEET - COM, M, regularization=1e-6)
    np.testing.assert_allclose(df.sum(axis=0), 0.0, atol=1e-9)
    moment = np.cross(FEET - COM, df).sum(axis=0)
    np.testing.assert_allclose(moment, M, rtol=1e-4)


def test_weights_put_the_resultant_at_the_cop():
    cop = np.array([0.05, 0.02, 0.0])
    w = area_weights(FEET, cop)
    np.testing.assert_allclose(w.sum(), 1.0)
    np.testing.assert_allclose(w @ FEET[:, :2], cop[:2], atol=1e-12)
    pair = FEET[[1, 2]]  # the diagonal front-right / hind-left
    w2 = line_weights(pair, np.array([0.1, -0.05, 0.0]))
    p = w2 @ pair
    # The projection of the CoP onto the segment: p - cop is perpendicular to it.
    np.testing.assert_allclose(
        (p[:2] - [0.1, -0.05]) @ (pair[0, :2] - pair[1, :2]), 0.0, atol=1e-12
    )


def test_support_line_projection_leaves_no_moment_about_the_line():
    pair = FEET[[1, 2]]
    f = onto_support_line_plane_eq13(np.array([5.0, 20.0, 390.0]), pair, COM)
    axis = pair[0] - pair[1]
    # Eq. (13): the moment of f (acting through c) about the support line vanishes.
    np.testing.assert_allclose(np.cross(COM - pair[1], f) @ axis, 0.0, atol=1e-9)


def test_friction_clip_keeps_each_force_in_the_cone():
    normals = np.tile([0.0, 0.0, 1.0], (3, 1))
    f = np.array([[50.0, 0.0, 40.0], [0.0, 1.0, -3.0], [1.0, 1.0, 100.0]])
    out = friction_clip(f, normals, 0.8, min_normal_force=5.0, friction_margin=0.9)
    assert np.all(out[:, 2] >= 5.0 - 1e-12)
    np.testing.assert_array_less(np.hypot(out[:, 0], out[:, 1]), 0.9 * 0.8 * out[:, 2] + 1e-12)
    np.testing.assert_allclose(out[2], f[2])  # inside the cone: unchanged


def test_split_net_force_sums_to_the_net_force():
    f = np.array([10.0, -4.0, 392.0])
    f_out, f_feet = split_net_force(
        f,
        np.array([1.0, 2.0, 0.5]),
        FEET,
        np.tile([0.0, 0.0, 1.0], (4, 1)),
        COM,
        0.8,
        min_normal_force=5.0,
        friction_margin=0.9,
        regularization=1e-3,
    )
    np.testing.assert_allclose(f_out, f)  # four feet: no support-line projection
    np.testing.assert_allclose(f_feet.sum(axis=0), f, rtol=1e-9)


def test_horizon_schedule_puts_each_pair_around_its_foothold(walk_flat_sqp):
    plan = walk_flat_sqp.plan
    schedule = horizon_schedule(plan, 0, Robot(), lambda x, y: 0.0 * x)
    sos = np.asarray(plan.step_of_sample)
    for k in np.flatnonzero(sos >= 0):
        legs = np.flatnonzero(schedule.stance[k])
        assert len(legs) == 2
        midpoint = schedule.foot[k, legs].mean(axis=0)
        np.testing.assert_allclose(midpoint[:2], plan.footholds[sos[k], :2], atol=1e-12)
        # The next stance of a standing foot is the sample itself.
        np.testing.assert_array_equal(schedule.next_stance[k, legs], k)
