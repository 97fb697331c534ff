"""The whole-body controller's stance (a mixin of `QuadrupedController`): the stance QP
(`control.whole_body_qp`) with the force split as its fallback, the torso's attitude
moment, and the contact events that move the MPC's clock and footholds
(`control.contact_events`)."""

from __future__ import annotations

import math

import numpy as np

from drake_locomotion.control.contact_events import (
    CONTACT_GAP,
    LIFTOFF_SPEED,
    effective_stance,
    foot_in_contact,
)
from drake_locomotion.control.pitch_reference import PitchRamp
from drake_locomotion.control.takeoff import ARC_WINDOW


def _skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


# [ẑ]×, the flat ground's normal.
_SKEW_UP = _skew(np.array([0.0, 0.0, 1.0]))


class StancePhases:
    """Stance methods of `QuadrupedController` (its state, its gains)."""

    # The stance's pitch reference toward a terrain pitch (`_stance_pitch`), and the
    # time of the last decision that read it [s] (None: none yet).
    _pitch_ramp: PitchRamp | None = None
    _pitch_time: float | None = None

    def _solve_stance_qp(self, f, M, legs, p_contact, normals, c, tau, split):
        """The stance feet's forces from the whole-body stance QP (`StanceQp`): the net
        force `f` (Eq. 13-projected on two feet) and the attitude moment `M` about the
        true CoM `c`, each leg's torque u = τ_leg - J_Cᵀ f_i within its effort limits
        (J_C the contact point's translational Jacobian on the leg's joints, τ the
        gravity compensation). The closed-form split (`split()`, returning the net force
        and the feet's forces) is the fallback."""
        # Per stance leg (n, 3, 3): the sphere centre's translational and angular
        # Jacobians on the leg's joints, in one gather each.
        key = tuple(legs)
        index = self._stance_index.get(key)
        if index is None:
            cols = self._leg_v[legs]  # (n, 3)
            index = self._stance_index[key] = (
                cols,
                self._leg_rows[legs][:, :, None],
                cols[:, None, :],
            )
        cols, rows, block_cols = index
        J_F, J_w = self._J[rows, block_cols], self._J_w[rows, block_cols]
        # v_C = v_F + ω × (-r n) = v_F + r [n]× ω.
        if self._flat:
            n_x = _SKEW_UP
        elif normals is self._skews_of[0]:  # the terrain's constant normal rows
            n_x = self._skews_of[1]
        else:
            n_x = np.array([_skew(n) for n in normals])
            self._skews_of = (normals, n_x)
        jac = J_F + self._foot_radius * (n_x @ J_w)
        bias, effort = tau[cols], self._effort_v[cols]
        # The moment the QP is asked: about the true CoM, the one the torso turns about.
        out = self._stance_qp.solve(
            f,
            M,
            p_contact,
            normals,
            c,
            self._mu,
            jacobians=jac,
            bias=bias,
            effort=effort,
        )
        if out.status != "solved":
            self.qp_failures += 1
            return split()[1]
        return out.forces

    def _measure_foothold(self, measured, info, solution, k, planned, legs, early, p_feet):
        """The `measured_foothold` output: the step the feet stand on, and whether
        the robot took off early (see the port's description)."""
        lists = self._schedule_lists
        sos = lists.step_of_sample
        any_planned = lists.any_stance[k]
        if any_planned and not legs and np.any(early[planned] == 2.0):
            measured[5] = 1.0
            return
        contact = self.last_contact.tolist()
        if not legs or not all([contact[leg] for leg in legs]):
            return
        if any_planned:
            pattern, j = planned, sos[k]
        else:  # an early touchdown: the feet of the next stance
            nxt = [kn for kn in lists.next_stance[k] if kn >= 0]
            if not nxt:
                return
            kn = min(nxt)
            pattern, j = info.stance[kn], sos[kn]
        pattern = pattern.tolist()
        if sorted(legs) != [i for i in range(4) if pattern[i]]:
            return
        # The midpoint of the contact points, at the mean of the ground heights under
        # them (the MPC's Eq. 11 point; Eq. 15's pair rule, so that a pair straddling a
        # step's edge stands at half its height).
        feet = p_feet.tolist()
        n = len(legs)
        mid_x = mid_y = ground = 0.0
        for leg in legs:  # in the order numpy's sum over the rows adds them
            x, y = feet[leg][0], feet[leg][1]
            mid_x += x
            mid_y += y
            ground += self._height_at(x, y)
        measured[:5] = (1.0, int(solution.first_step) + j, mid_x / n, mid_y / n, ground / n)

    def _ground_normals(self, p_feet: np.ndarray, legs) -> np.ndarray:
        """The terrain's unit normals under the sphere centres of `legs` (n, 3): the
        same array per count on terrain whose normal is constant."""
        if self._normal_rows is not None:
            return self._normal_rows[len(legs)]
        legs = list(legs)
        return self._terrain.normal(p_feet[legs, 0], p_feet[legs, 1])

    def _feet_in_contact(self, p_feet: np.ndarray, v_feet: np.ndarray) -> np.ndarray:
        """Per foot, on the ground (`contact_events.foot_in_contact`), from the sphere
        centres `p_feet` (4, 3) [m] and their velocities `v_feet` (12) [m/s]."""
        if self._flat:
            h, r = self._flat_height, self._foot_radius
            z, vz = p_feet[:, 2].tolist(), v_feet[2::3].tolist()
            return np.array(
                [(z[i] - h) - r < CONTACT_GAP and vz[i] < LIFTOFF_SPEED for i in range(4)]
            )
        else:
            normals = self._ground_normals(p_feet, range(4))
            ground = np.array([self._terrain_height(x, y) for x, y in p_feet[:, :2].tolist()])
            gap = (p_feet[:, 2] - ground) * normals[:, 2] - self._foot_radius
            speed = np.einsum("ij,ij->i", v_feet.reshape(4, 3), normals)
        return foot_in_contact(gap, speed)

    def _contact_stance(
        self,
        info,
        k,
        t,
        planned,
        was_stance,
        early,
        p_feet,
        v_feet,
        liftoff_time,
        c_dot,
        landing_state,
    ) -> np.ndarray:
        """The feet standing at tick t: the plan's schedule corrected by the feet's
        contact (`contact_events.effective_stance`); updates the `early` flags."""
        contact = self._feet_in_contact(p_feet, v_feet)
        # Per foot: the swing phase and whether it took off in its planned stance.
        phase = [0.0] * 4
        took_off = [False] * 4
        early_of, liftoff_of = early.tolist(), liftoff_time.tolist()
        next_k = self._swing_next
        pre_flight_end = False
        self._takeoff_time = None
        self._arc_takeoff = None
        self._flight_next = False
        lists = self._schedule_lists
        run_end, next_stance = lists.run_end[k], lists.next_stance
        for leg, planned_leg in enumerate(planned.tolist()):
            if planned_leg:
                took_off[leg] = early_of[leg] == 2.0
                k1 = run_end[leg]  # the last sample of this stance
                if k1 + 1 < info.n and not lists.any_stance[k1 + 1]:
                    t_end = info.t0 + (k1 + 1) * info.dt
                    self._flight_next = True
                    if t_end - t < self._gains.takeoff_window:
                        pre_flight_end = True
                        self._takeoff_time = t_end
                        self._takeoff_velocity = info.com_velocity[k1 + 1]
                        self._takeoff_height = float(info.com_position[k1 + 1][2])
                    if 0.0 < self._gains.takeoff_arc_stroke and t_end - t < ARC_WINDOW:
                        self._arc_takeoff = (
                            float(info.com_position[k1 + 1][2]),
                            info.com_velocity[k1 + 1],
                            t_end,
                            info.com_position[k1 + 1][:2],
                        )
                # A foot that took off early flies to its stance after this one.
                next_k[leg] = next_stance[k1 + 1][leg] if k1 + 1 < info.n else -1
            else:
                kn = next_stance[k][leg]
                next_k[leg] = kn
                t1 = info.t0 + kn * info.dt if kn >= 0 else info.t_end
                phase[leg] = (t - liftoff_of[leg]) / max(t1 - liftoff_of[leg], 1e-3)
        if not lists.any_stance[k]:
            landing_state[:] = 1.0  # a planned flight: every foot lands from it
        landing = landing_state != 0.0
        stance, touched = effective_stance(
            planned,
            was_stance != 0.0,
            contact,
            early == 1.0,
            phase,
            took_off,
            pre_flight_end,
            landing,
        )
        landing_state[stance] = 0.0
        if self._takeoff_time is not None and self._take_off_now(t, planned, p_feet, c_dot):
            stance &= ~planned
        self._reaching[:] = False
        for leg in range(4):
            if planned[leg] and not stance[leg]:
                if took_off[leg] or was_stance[leg] != 0.0:
                    early[leg] = 2.0  # took off early: flies until its next stance
                else:
                    next_k[leg] = k  # late touchdown: reach for this stance's foothold
                    self._reaching[leg] = True
            elif planned[leg]:
                early[leg] = 0.0
            else:
                early[leg] = 1.0 if touched[leg] else 0.0
        self.last_contact = contact
        return stance

    def _terrain_pitch(self, c: np.ndarray, heading: float) -> float:
        """The torso pitch that keeps the hips equally high above the terrain under
        them, along the heading: -atan((h_front - h_hind) / 2 L), clipped to
        ±`max_terrain_pitch` [rad] (0 on flat ground)."""
        if self._flat:
            return 0.0
        L = self._robot.hip_half_length
        u = np.array([np.cos(heading), np.sin(heading)])
        front = c[:2] + L * u
        hind = c[:2] - L * u
        rise = float(self._terrain_height(*front)) - float(self._terrain_height(*hind))
        limit = self._gains.max_terrain_pitch
        return float(np.clip(-np.arctan2(rise, 2.0 * L), -limit, limit))

    def _stance_pitch(
        self, t: float, c: np.ndarray, heading: float, R_WB: np.ndarray, w_WB: np.ndarray, legs
    ) -> tuple[float, tuple | None]:
        """The stance's pitch target [rad] and its feed-forward (θ̇_d [rad/s], θ̈_d
        [rad/s²], the unit direction of the line through two stance feet or None) or
        None: the terrain pitch (`_terrain_pitch`) and None, or with
        `straddle_pitch_time` T > 0 on a terrain that is not a plane (a step's edge
        under the hips) and a terrain pitch not level, a quintic reference
        (`control.pitch_reference.PitchRamp`) reaching it within T: from the torso's
        measured pitch and pitch rate about the heading's y axis at a stance's first
        decision, from the reference's own state when the target changes within it."""
        target = self._terrain_pitch(c, heading)
        T = self._gains.straddle_pitch_time
        if T <= 0.0 or self._terrain.is_affine:
            # Off, or a plane (flat or a slope): its constant pitch stays a set point
            # (on jump_slope the reference in every stance fell at the first flights,
            # 1.28 and 1.33 s, where the set point runs 5 s).
            return target, None
        last, self._pitch_time = self._pitch_time, t
        if last is None or t - last > 1.5 * self._period * self._force_every:
            self._pitch_ramp = None  # a new stance (after a flight)
        ramp = self._pitch_ramp
        if ramp is None and target == 0.0:
            return target, None
        if ramp is None:
            ch, sh = math.cos(heading), math.sin(heading)
            theta = math.atan2(-R_WB[2, 0], R_WB[0, 0] * ch + R_WB[1, 0] * sh)
            rate = float(w_WB[1]) * ch - float(w_WB[0]) * sh
            ramp = self._pitch_ramp = PitchRamp(t, T, theta, rate, target)
        elif target != ramp.theta1:
            theta, rate, _ = ramp.sample(t)
            ramp = self._pitch_ramp = PitchRamp(t, T, theta, rate, target)
        theta, rate, acceleration = ramp.sample(t)
        line = None
        if len(legs) == 2:
            line = self._p_feet[legs[0]] - self._p_feet[legs[1]]
            line = line / max(float(np.linalg.norm(line)), 1e-9)
        return theta, (rate, acceleration, line)

    def _attitude_moment(
        self,
        R_WB: np.ndarray,
        heading: float,
        w_WB: np.ndarray,
        c: np.ndarray,
        pitch: float = 0.0,
        momentum_target: np.ndarray | None = None,
        pitch_track: tuple | None = None,
    ) -> np.ndarray:
        """M = K_R e_R - K_ω ω - K_L (L - L_d) [N·m]: the attitude PD in the heading frame
        toward roll = 0, pitch = `pitch`, yaw = `heading`, and the damping of the whole
        robot's angular momentum L about its CoM `c` (in the controller's plant
        context) toward `momentum_target` L_d (None: 0). With `pitch_track` (θ̇_d,
        θ̈_d, d) the part about the heading's y axis ŷ is the torso's,

            M_ŷ = I_yy (θ̈_d - K_L (ω·ŷ - θ̇_d)) (ŷ - (ŷ·d) d),

        its pitch rate error damped instead of L·ŷ (the legs' own momentum, -0.6
        N·m·s in step_transition's straddling stance with the torso at rest, held it 6°
        off its target) and the reference's acceleration given; on two feet d is their
        line's unit direction (else 0): a moment along it is one they cannot give, and
        the stance QP would trade it for a sideways force."""
        key = (heading, pitch)
        if key == self._attitude_key:  # the heading of the last tick (a horizon sample's)
            R_d, R_dT = self._attitude_target
        else:
            cy, sy = math.cos(heading), math.sin(heading)
            R_d = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])  # rotation_z
            if pitch != 0.0:
                cp, sp = np.cos(pitch), np.sin(pitch)
                R_d = R_d @ np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
            R_dT = R_d.T
            self._attitude_key, self._attitude_target = key, (R_d, R_dT)
        E = (R_d @ R_WB.T).tolist()
        e_W = np.array([E[2][1] - E[1][2], E[0][2] - E[2][0], E[1][0] - E[0][1]])
        e_W *= 0.5
        M = R_d @ (self._att_kp * (R_dT @ e_W) - self._att_kd * (R_dT @ w_WB))
        if self._gains.momentum_kd > 0.0:
            L = self._plant.CalcSpatialMomentumInWorldAboutPoint(self._context, c).rotational()
            if momentum_target is not None:
                L = L - momentum_target
            if pitch_track is not None:
                rate, acceleration, line = pitch_track
                y = R_d[:, 1]
                L = L - (L @ y) * y
                pitch = self._inertia_yy * (
                    acceleration - self._gains.momentum_kd * (float(w_WB @ y) - rate)
                )
                M = M + pitch * (y if line is None else y - (y @ line) * line)
            M -= self._gains.momentum_kd * L
        return M

    def _takeoff_momentum_target(self, heading: float) -> np.ndarray | None:
        """In the take-off window, the angular momentum about the CoM the stance leaves
        with (`takeoff_pitch_momentum` κ): L_d = I_yy κ v_to ŷ_h, ŷ_h the heading's y
        axis, v_to the plan's take-off velocity along the heading. Through a flight of
        duration T the legs, held over the ground while the body travels v_to T,
        sweep back against the hips and turn the torso nose-up by about κ v_to T; with
        L conserved the whole robot turns nose-down by L_d T / I_yy = κ v_to T, the
        same (the conservation of angular momentum about the CoM in flight, the
        centroidal dynamics' k̇ = Σ (p_i - c) × f_i = 0 with no contact). None: off,
        or not in a take-off window."""
        kappa = self._gains.takeoff_pitch_momentum
        if kappa <= 0.0 or self._takeoff_time is None:
            return None
        ch, sh = math.cos(heading), math.sin(heading)
        v = self._takeoff_velocity
        v_to = float(v[0]) * ch + float(v[1]) * sh
        return (self._inertia_yy * kappa * v_to) * np.array([-sh, ch, 0.0])
