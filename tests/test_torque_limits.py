"""A swing leg's torques kept within a fraction of their limits (`control.torque_limits`)."""

import numpy as np

from drake_locomotion.control.torque_limits import limit_swing_forces, swing_force_scale


def test_swing_force_scale_puts_the_worst_joint_at_its_limit():
    rng = np.random.default_rng(3)
    for _ in range(200):
        bias = rng.uniform(-5.0, 5.0, 3)
        torque = rng.uniform(-80.0, 80.0, 3)
        limit = rng.uniform(10.0, 40.0, 3)
        alpha = swing_force_scale(bias, torque, limit)
        assert 0.0 <= alpha <= 1.0
        scaled = np.abs(bias + alpha * torque)
        assert (scaled <= limit + 1e-9).all()
        if alpha < 1.0:  # the largest such α: one joint at its limit
            assert np.isclose((scaled / limit).max(), 1.0)
        else:
            assert (np.abs(bias + torque) <= limit).all()


def test_swing_force_scale_is_zero_when_the_bias_alone_passes_a_limit():
    assert swing_force_scale(np.array([12.0, 0, 0]), np.array([1.0, 1, 1]), np.full(3, 10.0)) == 0.0


def test_limit_swing_forces_scales_only_the_swing_legs_that_pass():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(12, 18)) * 0.3
    leg_cols = [slice(6 + 3 * i, 9 + 3 * i) for i in range(4)]
    effort = np.full(18, np.inf)
    effort[6:] = 20.0
    F = np.zeros(12)
    F[3:6] = [400.0, -300.0, 200.0]  # leg 1: far past its limits
    F[6:9] = [1.0, 1.0, 1.0]  # leg 2: well within
    tau = np.zeros(18)
    tau[leg_cols[1]] = [1.0, -2.0, 0.5]
    before = F.copy()
    limit_swing_forces(F, tau, J, [1, 2], leg_cols, effort, 0.9)
    u1 = tau[leg_cols[1]] + J[3:6][:, leg_cols[1]].T @ F[3:6]
    assert np.isclose(np.abs(u1).max(), 0.9 * 20.0)
    assert np.allclose(F[3:6] / before[3:6], F[3] / before[3])  # same direction
    assert np.array_equal(F[6:9], before[6:9])
