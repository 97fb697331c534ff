"""The whole-body controller's torque ticks (a mixin of `QuadrupedController`): with
`ControllerGains.force_every` = N > 1 the controller decides every N-th tick (contact
events, net force, attitude moment, stance QP, swing targets, measured foothold) and,
at the ticks between, turns those decisions into joint torques with the plant's
kinematics of that tick:

    u = -τ_g(q) + J(q)ᵀ F,  F_i = -f_i (stance, the decision tick's forces),
    F_i = K_s (p_d + ṗ_d (t - t_d) - p_i) + D_s (ṗ_d - ṗ_i) (swing),

τ_g, the feet's Jacobians J (with the contact point's lever, `QuadrupedController`
step 5) and the swing feet's positions and velocities p_i, ṗ_i of this tick, the swing
target (p_d, ṗ_d) of the decision tick t_d carried along its velocity, and the swing
legs' joint damping. The discrete state (stance memory, lift-offs, measured foothold)
changes at decision ticks only. A tick between decisions decides after all when a
foot's contact (`contact_events.foot_in_contact`) changed since the last decision (the
contact events keep the every-tick timing), or when the last decision's torques used
more than `ControllerGains.split_torque_ratio` of a joint's effort limit.

With `ControllerGains.split_adaptive` a tick between decisions also decides (round 18's
diagnosis, docs/notes/speed.md: 80 % of the torque ticks' squared torque error against
the decision the tick would have made fell at the first tick that sees a new MPC
solution, 15 % in the first 10 ms after a planned contact change):
- at the first tick whose MPC solution is not the decision's (a new period);
- while the decision's MPC solution is a failed period's;
- within `ControllerGains.split_step_window` after a planned contact change of the
  horizon's schedule (any foot's planned stance switching), and at the next one.

Off by default (force_every = 1: every tick decides, the torques bit for bit those of
the controller without this module). force_every = 2 makes the multibody loop of
push_recovery about 1.2-1.3x faster over CPU time, but the runs at the edge of their
limits change outcome: push_recovery_3x halts and gives up instead of reaching, or
fails 12-45 MPC periods where main fails none; with `split_adaptive` it reached with 0
failed periods at 5 start shifts, for ~2 % more decided ticks (docs/notes/speed.md,
round 18)."""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable


@dataclass
class TorqueDecision:
    """What a decision tick leaves for the torque ticks after it."""

    # Time of the decision tick [s].
    t: float
    # The stance feet's rows of F (3 per foot) and their values -f_i [N] (None: no
    # stance foot), and f_i × n_i on those rows (12), for the contact point's lever.
    stance_rows: np.ndarray | None
    stance_force: np.ndarray | None
    force_cross_normal: np.ndarray | None
    # Per swing foot: (leg, p_d [m], ṗ_d [m/s]) of its sphere centre.
    swing: list
    # Whether a joint's torque there used more than `split_torque_ratio` of its
    # effort limit: the next tick decides too.
    stressed: bool = False
    # The feet on the ground at the decision tick (None: not checked, no horizon); a
    # tick at which one of them touches down or leaves decides.
    contact: np.ndarray | None = None
    # `split_adaptive`: the MPC solution the decision read (None: none), whether it is a
    # failed period's, and the planned contact changes around the decision tick: the
    # last one at or before it and the next one after it [s] (-inf / inf: none).
    solution: object = None
    failed: bool = False
    switches: tuple = (-np.inf, np.inf)


class TorqueTicks:
    """Torque ticks of `QuadrupedController` (its plant, state and gains)."""

    def _decision_due(self, context, t: float) -> bool:
        """Whether the tick at t decides (see the module docstring): every
        `force_every`-th tick of the period grid, any tick with no decision of the
        last `force_every` - 1 ticks to carry, and with `split_adaptive` the ticks of
        its triggers."""
        every = self._force_every
        if every <= 1:
            return True
        decision = self._decision
        if decision is None or decision.stressed:
            return True
        if not 0.0 < t - decision.t < (every - 0.5) * self._period:
            return True
        if self._split_adaptive and self._adaptive_due(context, t, decision):
            return True
        return round(t / self._period) % every == 0

    def _adaptive_due(self, context, t: float, decision: TorqueDecision) -> bool:
        """`split_adaptive`'s triggers (the module docstring): a new MPC solution, a
        failed period's, or t within `split_step_window` after a planned contact change
        (or at or past the next one)."""
        if decision.failed:
            return True
        solution = self.mpc_solution_input.Eval(context) if self._has_mpc(context) else None
        if solution is not decision.solution:
            return True
        last, following = decision.switches
        return t - last < self._split_step_window or t >= following - 1e-9

    def _planned_switches(self, info, k: int) -> tuple:
        """(last, next): the times of the planned contact changes of the horizon's
        schedule at or before sample k and after it [s] (-inf / inf: none). A horizon
        starts at its period's sample, so a change at its first sample is seen against
        the planned stance of the decision before (kept); the changes' sample indices
        are kept per horizon."""
        if self._switch_info is not info:
            changed = (info.stance[1:] != info.stance[:-1]).any(axis=1)
            self._switch_samples = (np.flatnonzero(changed) + 1).tolist()
            self._switch_info = info
        planned = info.stance[k].tolist()
        if planned != self._switch_planned:
            if self._switch_planned is not None:
                self._switch_last = info.t0 + k * info.dt
            self._switch_planned = planned
        samples = self._switch_samples
        i = bisect.bisect_right(samples, k)
        last = info.t0 + samples[i - 1] * info.dt if i > 0 else -np.inf
        following = info.t0 + samples[i] * info.dt if i < len(samples) else np.inf
        return max(last, self._switch_last), following

    def _torque_tick(self, context, discrete_state, t: float) -> bool:
        """The actuation of a tick between decisions (the module docstring's u); False
        (nothing written) when a foot's contact changed since the decision: the tick
        decides instead."""
        decision = self._decision
        plant, ctx = self._plant, self._context
        x = self.plant_state_input.Eval(context)
        plant.SetPositionsAndVelocities(ctx, x)
        v = x[self._nq :]
        tau = -plant.CalcGravityGeneralizedForces(ctx)
        J, J_w = self._J, self._J_w
        kv, world, zero3 = JacobianWrtVariable.kV, self._world, self._zero3
        for i, frame in enumerate(self._foot_frames):
            Ji = plant.CalcJacobianSpatialVelocity(ctx, kv, frame, zero3, world, world)
            J[3 * i : 3 * i + 3] = Ji[3:]
            J_w[3 * i : 3 * i + 3] = Ji[:3]
        p_feet = self._p_feet
        for i, body in enumerate(self._foot_bodies):
            p_feet[i] = plant.EvalBodyPoseInWorld(ctx, body).translation()
        if decision.contact is not None:
            if (self._feet_in_contact(p_feet, J @ v) != decision.contact).any():
                return False
        F = np.zeros(12)
        if decision.stance_rows is not None:
            F[decision.stance_rows] = decision.stance_force
            tau -= self._foot_radius * (J_w.T @ decision.force_cross_normal)
        if decision.swing:
            gains = self._gains
            kp, kd, damping = gains.swing_kp, gains.swing_kd, gains.swing_joint_damping
            elapsed = t - decision.t
            for leg, p_d, v_d in decision.swing:
                rows = slice(3 * leg, 3 * leg + 3)
                F[rows] = kp * (p_d + elapsed * v_d - p_feet[leg]) + kd * (v_d - J[rows] @ v)
                cols = self._leg_cols[leg]
                tau[cols] -= damping * v[cols]
        tau += J.T @ F
        tau_u = tau[self._u_v]
        actuation = discrete_state.get_mutable_value(self._actuation_group)
        actuation[:] = np.minimum(np.maximum(tau_u, -self._effort), self._effort)
        return True
