"""The whole-body controller's take-off and flight (a mixin of `QuadrupedController`):
the push-off to the plan's flight (`control.takeoff`), the crouch before it, when to
leave the ground, and the touchdown posture of the landing feet."""

from __future__ import annotations

import time

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drake_locomotion.control.takeoff import (
    ARC_MIN_SHORTFALL,
    arc_stroke,
    attitude_error,
    common_landing_gap,
    contact_point_velocity,
    energy_takeoff_velocity,
    flight_attitude_torques,
    landing_line_shift,
    landing_place_acceleration,
    landing_posture,
    lowest_reach_gap,
    plan_arc_point,
    pushoff_acceleration,
    reach_rise,
    rise_before,
    slip_damping_force,
    stroke_time,
    timed_push_starts,
)
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive.landing_foothold import (
    ballistic_state,
    impact_velocity_change,
    landing_line_offset,
    line_frame,
    raibert_line_offset,
)

# The part of `takeoff_max_acceleration` a push from the stance's low delivers (the
# knees bind: 26-28 of 30 m/s² measured, round 19 jump19's envelope) [-].
PUSH_EFFICIENCY = 0.9
# The largest horizontal acceleration of the arc stroke's push to the landing place,
# per unit of its vertical c̈_z + g (within the feet's friction cone, μ 0.6-1) [-].
ARC_FRICTION = 0.3
# How far inside the plan's leg length bounds (Eq. 9) the take-off's crouch and
# push-off keep the point-mass leg [m].
LEG_BOUND_MARGIN = 0.005
# The landing CoP shift does not move a foot where the ground rises or falls more than
# this per metre of shift (a step's edge) [-].
MAX_SHIFT_SLOPE = 0.5
# The flight attitude controller's weight of a leg whose foot is held off higher ground
# (against 1 for a free leg) [-].
EDGE_HELD_WEIGHT = 1e4


def touchdown_fall(v_z: float, time_left: float, g: float) -> float:
    """How far a ballistic CoM falling at v_z [m/s] drops in `time_left` [s] (the
    flight phase of Eq. (8): c̈ = -g ẑ), -v_z T + g T²/2, at least 0 [m]."""
    T = max(time_left, 0.0)
    return max(0.0, -v_z * T + 0.5 * g * T * T)


class FlightPhases:
    """Take-off and flight methods of `QuadrupedController` (its state, its gains)."""

    # The flight in progress for `_landing_foothold`: [its first tick's time, the
    # solved landing points or None before the solve, the last solve's time], None
    # while a foot stands.
    _landing_flight = None
    # The CoM's horizontal position at the last decision tick of a flight, for
    # `_carry_free_feet` (None outside a flight).
    _carry_last = None

    def _touchdown_posture(
        self,
        targets: dict,
        flying: list,
        c_dot: np.ndarray,
        t: float = 0.0,
        info=None,
        airborne: list | None = None,
        c: np.ndarray | None = None,
    ) -> None:
        """The touchdown posture of the feet in a flight (`control.takeoff`): each
        foot's swing target held within `landing_reach` of the leg's length from its
        hip, and at least the common landing gap above its own ground (the feet of a
        landing touch down together, on a step's two levels too); with
        `landing_gap_pair_only` the gap is the landing pair's alone (a foot that swings
        on through the landing held both 8-9 cm up at step_transition's planned
        touchdown, `benchmarks/flight_swing_probe.py`), and with `landing_gap_timed` at
        least the CoM's ballistic fall from tick t to the pair's planned touchdown
        (`touchdown_fall`: the held feet, moving with the CoM, touch then and not
        before). That fall ends at the first planned touchdown of any foot in the air
        (`airborne`, the swing legs; None: the landing pair's own), the end of the
        ballistic phase: the feet that leave a stance early (`takeoff_reach`) fly
        through the next landing, and their own touchdown one stance later gave a fall
        of metres, a target far above the hip that `landing_posture` put on its reach
        sphere's lowest point, under the ground (benchmarks/straddle_capacity_probe.py).
        With `landing_low_flight_margin` and the point-mass CoM `c`, a flight that
        falls below the horizon's lowers the landing pair to the pair's own gap
        (`_low_flight_reach`). Updates `targets` (leg -> (p_d, v_d)) in place; a held
        foot moves with the CoM."""
        if not flying:
            return
        reach = self._gains.landing_reach * self._leg_length
        r = self._foot_radius
        fixed_xy = self._gains.landing_fixed_xy
        hips, grounds, gaps = {}, {}, []
        landing = self._landing_pair(flying) if self._gains.landing_gap_pair_only else flying
        for leg in flying:
            hip = self._plant.EvalBodyPoseInWorld(self._context, self._hip_bodies[leg])
            hips[leg] = hip.translation()
            p_d = targets[leg][0]
            grounds[leg] = float(self._terrain_height(p_d[0], p_d[1]))
            if leg in landing:
                gaps.append(lowest_reach_gap(hips[leg], p_d[:2], grounds[leg] + r, reach))
        gap = common_landing_gap(gaps)
        if self._gains.landing_gap_timed and info is not None:
            first = landing if airborne is None else airborne
            kn = [int(self._swing_next[leg]) for leg in first]
            kn = [k for k in kn if k >= 0] if airborne is not None else kn
            if kn and min(kn) >= 0:
                t_td = info.t0 + min(kn) * info.dt
                gap = max(gap, touchdown_fall(float(c_dot[2]), t_td - t, -float(GRAVITY[2])))
        lowered, pair_gap = (), gap
        if self._gains.landing_low_flight_margin > 0.0 and c is not None and info is not None:
            lowered, pair_gap = self._low_flight_reach(
                info, targets, flying, hips, grounds, t, c, c_dot
            )
        for leg in flying:
            p_d, v_d = targets[leg]
            p_d = p_d.copy()
            held = False
            if p_d[2] < grounds[leg] + r + gap:
                p_d[2] = grounds[leg] + r + gap
                held = True
            if leg in lowered and p_d[2] > grounds[leg] + r + pair_gap:
                p_d[2] = grounds[leg] + r + pair_gap
                held = True
            p_d, clamped = landing_posture(hips[leg], p_d, reach)
            if held or clamped:
                v_d = c_dot
                if fixed_xy:
                    # The foothold stays put: the CoM's horizontal velocity in v_d would
                    # carry the foot (swing_kd / swing_kp) c_dot past it, about 1 cm.
                    v_d = np.array([0.0, 0.0, c_dot[2]])
            targets[leg] = (p_d, v_d)

    def _low_flight_reach(self, info, targets, flying, hips, grounds, t, c, c_dot) -> tuple:
        """(the landing pair's legs, their common landing gap [m]) when the tick is in
        a planned flight (no stance in the horizon at t), the CoM falls (ċ_z < 0) and
        its height `c` (point mass) is more than `landing_low_flight_margin` below the
        horizon's at t, else ((), 0): a take-off short of the horizon's (early, or
        slower) flies a lower arc, and feet that follow their swing arcs to the
        planned touchdown meet the ground late, the CoM fallen further and faster
        (step_transition's second landing: 0.565 m at -1.74 m/s against 0.652 m at
        -1.15 m/s where the hind foot's leg first reached the ground below). The pair's
        gap is `common_landing_gap` of the pair's own lowest-reach gaps
        (`lowest_reach_gap`, `landing_reach`), so both feet reach their ground
        together as soon as the one farther from it can."""
        k = int((t - info.t0) / info.dt + 1e-9)
        if not 0 <= k < info.n or self._schedule_lists.any_stance[k] or c_dot[2] >= 0.0:
            return (), 0.0
        planned = info.sample(k, t)[0]
        if float(c[2]) > float(planned[2]) - self._gains.landing_low_flight_margin:
            return (), 0.0
        pair = self._landing_pair(flying)
        reach = self._gains.landing_reach * self._leg_length
        r = self._foot_radius
        gaps = []
        for leg in pair:
            p_d = targets[leg][0]
            gaps.append(lowest_reach_gap(hips[leg], p_d[:2], grounds[leg] + r, reach))
        return tuple(pair), common_landing_gap(gaps)

    def _landing_pair(self, flying: list) -> list:
        """The flying legs that land first (the earliest next-stance sample among
        them): the feet whose reach sets the common landing gap with
        `landing_gap_pair_only` (the others swing on through that landing)."""
        kn = [int(self._swing_next[leg]) for leg in flying]
        first = min((k for k in kn if k >= 0), default=-1)
        return [leg for leg, k in zip(flying, kn) if k == first] if first >= 0 else flying

    def _landing_cop_shift(self, info, targets: dict, flying: list) -> None:
        """Moves the flying feet of the next stance's pair (both flying, both landing
        at the same sample) by `control.takeoff.landing_line_shift` toward the CoP of
        that sample's planned CoM and acceleration (the true CoM: the horizon's less
        `com_height_offset`). Updates `targets` in place."""
        max_shift = self._gains.landing_cop_max_shift
        kn = {leg: int(self._swing_next[leg]) for leg in flying}
        samples = {k for k in kn.values() if k >= 0}
        if max_shift <= 0.0 or len(samples) != 1:
            return
        k = samples.pop()
        legs = [leg for leg in range(4) if info.stance[k, leg]]
        if len(legs) != 2 or any(leg not in kn or kn[leg] != k for leg in legs):
            return
        com = info.com_position[k] - (0.0, 0.0, self._offset)
        feet = info.foot[k, legs]
        shift = landing_line_shift(
            feet, com, info.com_acceleration[k], -float(GRAVITY[2]), max_shift
        )
        size = float(np.hypot(shift[0], shift[1]))
        for p in feet:
            # Not across an edge (a step's): the MPC kept its footholds off it.
            rise = float(self._terrain_height(p[0] + shift[0], p[1] + shift[1])) - p[2]
            if abs(rise) > MAX_SHIFT_SLOPE * size:
                return
        for leg in legs:
            p_d, v_d = targets[leg]
            targets[leg] = (p_d + shift, v_d)

    def _landing_foothold(self, info, targets, flying, legs, k, t, c, c_dot, shift) -> bool:
        """The landing pair's footholds from the point-foot stance after the flight
        (`reactive.landing_foothold`), with `landing_pendulum` or `landing_raibert_gain`
        on: solved at the first tick `landing_solve_delay` after the last foot left
        the ground (and every `landing_resolve_period` after it, if > 0), from the
        ballistic touchdown state (the measured CoM `c`, `c_dot` carried to the
        touchdown) and the horizon's stance accelerations and take-off velocity; held
        as the feet's absolute landing points (replacing the MPC's foothold and the
        capture-point `shift`) until a foot stands. Updates `targets` in place; False
        when off or no solve applies (the caller then keeps the MPC's footholds)."""
        g = self._gains
        if not (g.landing_pendulum or g.landing_raibert_gain > 0.0):
            return False
        if legs:
            self._landing_flight = None
            return False
        if self._schedule_lists.any_stance[k]:
            return False  # an early take-off: solved once the planned flight begins
        if self._landing_flight is None:
            self._landing_flight = [t, None, t]
        start, solved, last = self._landing_flight
        period = g.landing_resolve_period
        if solved is None or (solved and period > 0.0 and t >= last + period - 1e-9):
            if t < start + g.landing_solve_delay - 1e-9:
                return False
            solved = self._solve_landing(info, k, t, c, c_dot) or solved
            self._landing_flight[1:] = [solved, t]
        if not solved:
            return False
        for leg, xy in solved.items():
            if leg not in targets:
                continue
            kn = int(self._swing_next[leg])
            if kn < 0:
                continue
            p_d, v_d = targets[leg]
            delta = np.zeros(3)
            delta[:2] = xy - info.foot[kn, leg, :2] - shift[:2]
            targets[leg] = (p_d + delta, v_d)
        return True

    def _swing_apex(self, info, k: int, kn: int) -> float:
        """The swing arc's height above the terrain [m]: `flight_swing_height` for a
        swing with a flight before its touchdown at sample kn (a foot that does not
        land next swings through the other pair's landing, whose impact drops the hips
        by up to 10 cm: at the 8 cm arc the hind swing foot struck the slope 40-50 ms
        after the touchdown, 5-7 N·s, in jump_slope), else the scenario's
        `swing_height`."""
        h = self._gains.flight_swing_height
        stance = getattr(info, "stance", None)  # None: a swing without its schedule
        if h <= 0.0 or kn < 0 or stance is None:
            return self._swing_height
        lists = self._schedule_lists
        if info is self._info and lists is not None:  # the tick's horizon: its lists
            flight = not all(lists.any_stance[k:kn])
        else:
            flight = not stance[k:kn].any(axis=1).all()
        return max(h, self._swing_height) if flight else self._swing_height

    def _solve_landing(self, info, k, t, c, c_dot) -> dict:
        """{leg: landing (x, y)} of the pair landing after the flight at sample k from
        one landing solve ({}: none applies: no landing in the horizon, or not a
        pair). Each solve is appended to `landing_solves` (time, offset, converged,
        CPU)."""
        g = self._gains
        nxt = info.next_stance[k]
        if not np.any(nxt >= 0):
            return {}
        first = int(nxt[nxt >= 0].min())
        pair = [leg for leg in range(4) if info.stance[first, leg]]
        if len(pair) != 2:
            return {}
        last = first
        while last + 1 < info.n and np.array_equal(info.stance[last + 1], info.stance[first]):
            last += 1
        gravity = -float(GRAVITY[2])
        t_plan = t_td = info.t0 + first * info.dt
        if g.landing_touchdown_gap:
            # The feet in their touchdown posture move with the CoM: they touch when it
            # has fallen by the pair's mean gap (20-30 ms after the plan's touchdown in
            # jump_slope).
            gaps = [
                self._p_feet[leg, 2]
                - self._foot_radius
                - float(self._terrain_height(self._p_feet[leg, 0], self._p_feet[leg, 1]))
                for leg in pair
            ]
            vz = float(c_dot[2])
            fall = max(float(np.mean(gaps)), 0.0)
            t_td = t + (vz + np.sqrt(vz * vz + 2.0 * gravity * fall)) / gravity
        c_td, v_td = ballistic_state(c, c_dot, max(t_td - t, 0.0), gravity)
        feet = info.foot[first, pair]
        started = time.process_time()
        jump = 0.0
        if g.landing_impact:
            # The impact's jump across the line, from the robot's state now carried
            # to the touchdown (the base falls; the joints keep their rates).
            plant, ctx = self._plant, self._context
            v = plant.GetVelocities(ctx).copy()
            v[self._v_torso + 5] -= gravity * max(t_td - t, 0.0)
            rows = np.concatenate([self._leg_rows[leg] for leg in pair])
            J_com = plant.CalcJacobianCenterOfMassTranslationalVelocity(
                ctx, JacobianWrtVariable.kV, self._world, self._world
            )
            dc = impact_velocity_change(plant.CalcMassMatrix(ctx), self._J[rows], J_com, v)
            _, n = line_frame(feet)
            jump = float(dc @ n)
            v_td = v_td + jump * n
        if g.landing_pendulum:
            solve = landing_line_offset(
                c_td,
                v_td,
                feet,
                info.com_acceleration[first : last + 1],
                info.dt,
                info.com_velocity[last + 1],
                g.landing_max_offset,
                gravity,
                None if self._flat else self._terrain_height,
                skip=max(t_td - t_plan, 0.0),
                foot_radius=self._foot_radius if g.landing_rolling_feet else 0.0,
            )
            offset, normal, converged = solve.offset, solve.normal, solve.converged
            v_pred = solve.takeoff_velocity
        else:
            offset, normal = raibert_line_offset(
                feet,
                v_td,
                info.com_velocity[last + 1],
                (last + 1 - first) * info.dt,
                g.landing_raibert_gain,
                g.landing_max_offset,
            )
            converged, v_pred = True, None
        cpu = time.process_time() - started
        edge = False
        if not self._flat:
            for p in feet:
                # Not across an edge (a step's): the MPC kept its footholds off it.
                x, y = p[0] + offset * normal[0], p[1] + offset * normal[1]
                rise = abs(float(self._terrain_height(x, y)) - p[2])
                edge = edge or rise > MAX_SHIFT_SLOPE * abs(offset)
        if not hasattr(self, "landing_solves"):
            self.landing_solves = []
        self.landing_solves.append(
            {
                "t": t,
                "touchdown": t_td,
                "takeoff": info.t0 + (last + 1) * info.dt,
                "offset": offset,
                "normal": normal,
                "converged": converged,
                "cpu": cpu,
                "v_touchdown": v_td,
                "v_target": info.com_velocity[last + 1].copy(),
                "v_predicted": v_pred,
                "impact_jump": jump,
                "pair": pair,
                "c_touchdown": c_td,
                "accelerations": info.com_acceleration[first : last + 1].copy(),
                "dt": info.dt,
                "mpc_feet": feet.copy(),
                "feet": feet + offset * normal,
                "edge": edge,
            }
        )
        if edge:
            return {}  # the MPC's footholds (and the landing CoP shift) then
        return {leg: feet[i, :2] + offset * normal[:2] for i, leg in enumerate(pair)}

    def _carry_free_feet(self, legs, swing, liftoff_position, c, k) -> None:
        """In a planned flight (no foot stands), moves the lift-off points of the swing
        feet that do not land next by `flight_carry_free_feet` times the CoM's
        horizontal motion since the last decision tick: their arcs start where the
        flying body has carried them.
        Updates `liftoff_position` (4, 3) in place."""
        last, self._carry_last = self._carry_last, None
        if legs or self._schedule_lists.any_stance[k]:
            return
        self._carry_last = c[:2].copy()
        if last is None:
            return
        kn = np.asarray(self._swing_next, dtype=int)
        first = int(kn[kn >= 0].min()) if np.any(kn >= 0) else -1
        step = self._gains.flight_carry_free_feet * (c[:2] - last)
        for leg in swing:
            if kn[leg] != first:
                liftoff_position[leg, :2] += step

    def _flight_attitude(self, tau: np.ndarray, v: np.ndarray, R_WB, heading, c, info) -> None:
        """In a flight (no foot stands), the joint torques' least change
        (`control.takeoff.flight_attitude_torques`) that gives the torso the angular
        acceleration ω̇_d = k_p e - k_d ω toward the landing attitude (the stance's:
        heading, the terrain's pitch) about the landing pair's diagonal d (the one
        axis two point feet cannot turn the torso about; all three axes for another
        landing), from the full dynamics v̇ = M⁻¹(τ_g - C v + B u) with the torques u
        the legs would apply. The landing pair's joints and the others' knees weigh
        `flight_landing_weight`, the others' hips 1. Updates `tau` (the actuated rows)
        in place."""
        g = self._gains
        plant, ctx = self._plant, self._context
        u0 = np.clip(tau[self._u_v], -self._effort, self._effort)
        Bu = np.zeros_like(tau)
        Bu[self._u_v] = u0
        M = plant.CalcMassMatrix(ctx)
        rhs = plant.CalcGravityGeneralizedForces(ctx) - plant.CalcBiasTerm(ctx) + Bu
        w_rows = slice(self._v_torso, self._v_torso + 3)
        Minv_w = np.linalg.solve(M, np.eye(M.shape[0])[:, w_rows]).T  # rows of M⁻¹
        w_dot0 = Minv_w @ rhs
        G = Minv_w[:, self._u_v]
        e = attitude_error(R_WB, heading, self._terrain_pitch(c, heading))
        w_dot_d = g.flight_attitude_kp * e - g.flight_attitude_kd * v[w_rows]
        kn = np.asarray(self._swing_next, dtype=int)
        first = int(kn[kn >= 0].min()) if np.any(kn >= 0) else -1
        weights = np.ones(len(self._u_v))
        for leg in range(4):
            joints = self._leg_v[leg] if kn[leg] == first else self._leg_v[leg][2:]
            weights[np.isin(self._u_v, joints)] = g.flight_landing_weight
            if self._edge_held[leg]:
                # A foot held off a step's riser does not turn the torso: moved, it
                # strikes the riser.
                weights[np.isin(self._u_v, self._leg_v[leg])] = EDGE_HELD_WEIGHT
        landing = [leg for leg in range(4) if kn[leg] == first] if first >= 0 else []
        error = w_dot_d - w_dot0
        if len(landing) == 2:
            p = info.foot[first, landing]
            d = np.array([p[0, 0] - p[1, 0], p[0, 1] - p[1, 1], 0.0])
            d /= max(float(np.linalg.norm(d)), 1e-9)
            G, error = d[None, :] @ G, np.array([d @ error])
        tau[self._u_v] = u0 + flight_attitude_torques(G, error, weights)

    def _slip_damping(self, F: np.ndarray, legs, v_feet: np.ndarray, normals) -> None:
        """In a horizon with a flight, a stance foot sliding faster than
        `stance_slip_speed` along the ground gets the damping force
        -`stance_slip_kd` v_t added to what the actuators put on it (the stance QP's
        forces assume a foot that sticks; one that slides turns them into its own
        acceleration). The slide is the sphere centre's velocity along the ground, or
        with `stance_slip_at_contact` the contact point's (`contact_point_velocity`):
        a rolling foot moves its centre over a contact point at rest. Updates `F` (12,
        the feet's actuator forces) in place."""
        if all(self._schedule_lists.any_stance):
            return
        g = self._gains
        v = self._plant.GetVelocities(self._context) if g.stance_slip_at_contact else None
        for leg, n in zip(legs, normals):
            rows = slice(3 * leg, 3 * leg + 3)
            v_f = v_feet[rows]
            if v is not None:
                v_f = contact_point_velocity(v_f, self._J_w[rows] @ v, n, self._foot_radius)
            F[rows] += slip_damping_force(v_f, n, g.stance_slip_speed, g.stance_slip_kd)

    def _foothold_point(self, legs) -> np.ndarray:
        """The point-mass foothold of the stance feet: their contact points' midpoint
        (the MPC's measured foothold) [m]."""
        p = self._p_feet[legs].mean(axis=0)
        return p - (0.0, 0.0, self._foot_radius)

    def _crouch(self, c_d: np.ndarray, legs) -> float:
        """`takeoff_crouch`, less where it would take the point-mass leg ||c_d - p||
        below the plan's leg_length_min (Eq. 9, with LEG_BOUND_MARGIN), which the MPC
        would then find violated at its first sample [m]."""
        room = float(np.linalg.norm(c_d - self._foothold_point(legs)))
        room -= self._robot.leg_length_min + LEG_BOUND_MARGIN
        return min(self._gains.takeoff_crouch, max(0.0, room))

    def _pushoff_rise(self, legs, c_pm, shift=None) -> float:
        """How far the CoM may still rise before a stance leg's hip-foot distance
        reaches `takeoff_reach` of the leg or the point-mass leg from the foothold the
        plan's leg_length_max (Eq. 9, with LEG_BOUND_MARGIN) [m]; with `shift` (3), of
        the hips and the CoM moved by it (where they will be)."""
        reach = self._gains.takeoff_reach * self._leg_length
        ctx = self._plant_context_for_hips
        if shift is not None:
            c_pm = c_pm + shift
        rise = min(
            reach_rise(
                self._plant.EvalBodyPoseInWorld(ctx, self._hip_bodies[leg]).translation()
                + (0.0 if shift is None else shift),
                self._p_feet[leg],
                reach,
            )
            for leg in legs
        )
        # Nor past the plan's leg_length_max (Eq. 9) from the foothold, which the MPC
        # would find violated at its last stance sample.
        return min(
            rise,
            reach_rise(
                c_pm,
                self._foothold_point(legs),
                self._robot.leg_length_max - LEG_BOUND_MARGIN,
            ),
        )

    def _pushoff_force(self, legs, c_pm, c_dot, t) -> float:
        """The vertical force of the push-off law (`control.takeoff`): m (a_z + g), a_z
        the acceleration that reaches the energy-equivalent take-off velocity within the
        rise the stance legs have left (at most `takeoff_max_acceleration`) [N]; sets
        the law's take-off velocity. With `takeoff_timed_push`, 0 (the hold) until the
        stroke's time (`_timed_push_hold`), then the law from v_z at least 0."""
        if self._arc_push is not None:
            a, self._pushoff_velocity = self._arc_push
            return (
                self._mass * (min(a, self._gains.takeoff_max_acceleration) - GRAVITY[2])
                if a > 0
                else 0.0
            )
        rise = self._pushoff_rise(legs, c_pm)
        g = -float(GRAVITY[2])
        v_to = float(self._takeoff_velocity[2])
        time_left = self._takeoff_time - t
        v_z = float(c_dot[2])
        if self._gains.takeoff_timed_push:
            if not self._timed_pushing:
                self._timed_pushing = self._timed_push_now(legs, c_pm, c_dot, rise, time_left)
            if not self._timed_pushing:
                return 0.0
            v_z = max(v_z, 1e-3)
        height = min(rise, rise_before(v_z, v_to, time_left))
        v_req = energy_takeoff_velocity(self._takeoff_height, v_to, c_pm[2] + height, g)
        self._pushoff_velocity = v_req
        a = pushoff_acceleration(v_z, v_req, rise, time_left)
        return self._mass * (min(a, self._gains.takeoff_max_acceleration) + g) if a > 0 else 0.0

    def _arc_stroke_reference(self, c_d, v_d, a_d, legs, c_pm, c_dot, t):
        """With `takeoff_arc_stroke` a_leg > 0, in the last `ARC_WINDOW` of a stance a
        flight follows: the stance's reference of the stroke aimed at the legs' reach
        on the plan's flight arc (`control.takeoff.arc_stroke`), the reach height
        z_reach = c_z + the rise the stance legs have left with the hips where they
        will be at the arc's point t* (moved by the mean of the CoM's horizontal
        velocity and the take-off's times t* - t; two passes from the plan's take-off
        time; the measured velocity alone predicted a reach 4.5 cm too high at +2 mm,
        the stroke accelerating the CoM forward), on a take-off whose height
        is more than `ARC_MIN_SHORTFALL` above z_reach (else main's law, unchanged).
        Before the stroke, the MPC's reference where it is lower than the stroke's low;
        in it, with `takeoff_arc_stroke_xy`, the horizontal push to the plan's landing
        place (`landing_place_acceleration`, within ARC_FRICTION of the vertical
        force). Sets the law's (acceleration, v*) for `_pushoff_force`. Returns
        (c_d, v_d, a_d)."""
        g = -float(GRAVITY[2])
        z_to, v_to, t_to, xy_to = self._arc_takeoff
        arc = (z_to, float(v_to[2]), t_to)
        t_star, z = t_to, float(c_pm[2])
        for _ in range(2):
            v_mean = 0.5 * (c_dot[:2] + v_to[:2])
            shift = np.array([v_mean[0], v_mean[1], 0.0]) * max(t_star - t, 0.0)
            z_reach = z + self._pushoff_rise(legs, c_pm, shift)
            t_star = plan_arc_point(*arc, z_reach, g)[0]
        if z_to - z_reach <= ARC_MIN_SHORTFALL:
            return c_d, v_d, a_d
        a_leg = self._gains.takeoff_arc_stroke
        ref, a, t_star, v_star = arc_stroke(t, z, float(c_dot[2]), z_reach, arc, a_leg, g)
        self._arc_push = (a, v_star)
        self.arc_strokes.append((t, z_reach, t_star, v_star, a))
        s = t_star - t
        if s > v_star / a_leg and c_d[2] <= ref[0]:
            return c_d, v_d, a_d
        c_d, v_d, a_d = np.array(c_d, dtype=float), np.array(v_d, dtype=float), np.array(a_d)
        c_d[2], v_d[2], a_d[2] = ref
        if self._gains.takeoff_arc_stroke_xy and s <= v_star / a_leg:
            # The stroke's horizontal push to the plan's landing place (where the
            # plan's CoM is when its arc comes back through the reach height).
            flight = 2.0 * v_star / g
            land = xy_to + v_to[:2] * (t_star + flight - t_to)
            a_xy = landing_place_acceleration(c_pm[:2], c_dot[:2], s, flight, land)
            cap = ARC_FRICTION * (a_d[2] + g)
            norm = float(np.hypot(a_xy[0], a_xy[1]))
            if norm > cap:
                a_xy = a_xy * (cap / norm)
            a_d[:2] = a_xy
        return c_d, v_d, a_d

    def _timed_push_now(self, legs, c_pm, c_dot, rise, time_left) -> bool:
        """Whether the timed push starts at this tick: the time left to the plan's
        take-off is the stroke's to the legs' reach (`timed_push_starts`), or a stroke
        started later no longer gives the plan's flight energy: the hips move on over
        the feet, so the reach at the stroke's end (the hips shifted by the horizontal
        velocity times the stroke's time) is what counts, and a stroke of
        PUSH_EFFICIENCY `takeoff_max_acceleration` over it gives v_z² + 2 a h."""
        g = -float(GRAVITY[2])
        v_to = float(self._takeoff_velocity[2])
        v_z = float(c_dot[2])
        v_full = energy_takeoff_velocity(self._takeoff_height, v_to, c_pm[2] + rise, g)
        shift = np.array([c_dot[0], c_dot[1], 0.0]) * min(stroke_time(rise, v_z, v_full), time_left)
        ahead = self._pushoff_rise(legs, c_pm, shift)
        v_full = energy_takeoff_velocity(self._takeoff_height, v_to, c_pm[2] + ahead, g)
        if timed_push_starts(time_left, ahead, v_z, v_full):
            return True
        a = PUSH_EFFICIENCY * self._gains.takeoff_max_acceleration
        return max(v_z, 0.0) ** 2 + 2.0 * a * ahead <= v_full * v_full

    def _timed_push_hold(self, c_d, v_d, a_d):
        """With `takeoff_timed_push`: the stance's reference in a take-off window held
        at the window's lowest reference height until the timed push starts (it
        follows the reference down, not up); out of a window the hold resets. Returns
        (c_d, v_d, a_d)."""
        if self._takeoff_time is None:
            self._timed_low = None
            self._timed_pushing = False
            return c_d, v_d, a_d
        if self._timed_pushing:
            return c_d, v_d, a_d
        if self._timed_low is None or c_d[2] < self._timed_low:
            self._timed_low = float(c_d[2])
            return c_d, v_d, a_d
        c_d, v_d, a_d = np.array(c_d, dtype=float), np.array(v_d, dtype=float), np.array(a_d)
        c_d[2], v_d[2], a_d[2] = self._timed_low, 0.0, 0.0
        return c_d, v_d, a_d

    def _take_off_now(self, t, planned, p_feet, c_dot) -> bool:
        """Whether the stance before a flight takes off at tick t: `takeoff_lead`
        before the plan's take-off, or once the CoM has the plan's vertical take-off
        velocity, or once a stance leg's hip-foot distance reaches `takeoff_reach` of
        the leg's length (a foot about to leave the ground alone)."""
        g = self._gains
        if t + g.takeoff_lead >= self._takeoff_time:
            return True
        v_to = self._takeoff_velocity[2]
        if self._pushoff_velocity is not None:
            v_to = self._pushoff_velocity
        if c_dot[2] >= v_to - 1e-3:
            return True
        ctx = self._plant_context_for_hips
        for leg in range(4):
            if planned[leg]:
                hip = self._plant.EvalBodyPoseInWorld(ctx, self._hip_bodies[leg]).translation()
                if np.linalg.norm(p_feet[leg] - hip) >= g.takeoff_reach * self._leg_length:
                    return True
        return False
