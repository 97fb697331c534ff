"""The swing foot's target of the whole-body controller (`QuadrupedController` step 6):
the quintic arc of `quadruped.swing_point` from the lift-off point to the next foothold,
in floats, held off a step's riser and bent round pillars (`control.swing`)."""

from __future__ import annotations

import math

import numpy as np

from drake_locomotion.control.swing import edge_clearance_progress, obstacle_detour
from drake_locomotion.point_mass import GRAVITY
from drake_locomotion.reactive.landing_foothold import landing_line_offset, point_foot_stance

# The walking line offset's integration step of the point-foot stances [s] (the
# pendulum's ω ≈ 5.5 1/s crouched: ω h ≈ 0.05).
WALK_STANCE_STEP = 0.01
# ... solved only when the touchdown is at most this fraction of the landing stance's
# duration away (the swing's later part: earlier, the prediction runs through more
# than a stance of the unstable pendulum) [-].
WALK_LINE_FROM = 0.5
# The trot's diagonal pairs (FL + HR, FR + HL): a pace's side pairs get no line offset
# (pace_walk ran 21-31 cm off its path with one, or fell; docs/notes round 14).
_DIAGONALS = ([0, 3], [1, 2])


class SwingTargets:
    """`QuadrupedController`'s swing-foot target (a mixin: it reads the controller's
    foot radius, pillars, terrain and gains)."""

    def _foothold_feedback_shift(self, c_pm, c_d, c_dot, v_d, failed: bool) -> np.ndarray:
        """The capture-point feedback on the landing points (x, y, 0) [m]: K_c (c - c_d)
        + K_v (ċ - ċ_d), at most foothold_max_shift long, or failed_foothold_max_shift
        while the MPC's period `failed` (the horizon followed was made from a state the
        robot has left; the linear inverted pendulum's stepping rule: a landing short
        of the capture point c + ċ/ω does not stop the CoM, one past it does)."""
        gains = self._gains
        sx = gains.foothold_kp * (c_pm[0] - c_d[0]) + gains.foothold_kv * (c_dot[0] - v_d[0])
        sy = gains.foothold_kp * (c_pm[1] - c_d[1]) + gains.foothold_kv * (c_dot[1] - v_d[1])
        max_shift = gains.failed_foothold_max_shift if failed else gains.foothold_max_shift
        norm = float(np.sqrt(sx * sx + sy * sy))
        if norm > max_shift:
            scale = max_shift / norm
            sx, sy = sx * scale, sy * scale
        return np.array([sx, sy, 0.0])

    def _walking_line_offset(self, info, k, t, swing, legs, c, c_dot, p_feet):
        """With `walk_line_max_offset` > 0, the offset e n̂ [m] of a walking pair's
        landing line across itself whose point-foot stance leaves with the horizon's
        velocity across the line (`reactive.landing_foothold.landing_line_offset`, the
        flight's landing pendulum on a walk): the feet standing now (a pair) carry the
        true CoM `c`, `c_dot` to the pair's touchdown as two point feet do (Eq. 13 with
        no strip: `point_foot_stance` on the horizon's accelerations along their line
        and vertically), and the swing pair's stance from there is integrated the same
        way on its line moved by e. Solved once per horizon and swing pair, in the
        swing's later part (`WALK_LINE_FROM`); None: off, not a swing from a diagonal
        pair to the other, or too early in the swing."""
        max_offset = self._gains.walk_line_max_offset
        if max_offset <= 0.0 or sorted(swing) not in _DIAGONALS or sorted(legs) not in _DIAGONALS:
            return None
        cached = self._walk_line
        if cached is not None and cached[0] is info and cached[1] == swing:
            return cached[2]
        kn = {int(self._swing_next[leg]) for leg in swing}
        out = None
        k0 = kn.pop() if len(kn) == 1 else -1
        if k0 > k and [leg for leg in range(4) if info.stance[k0, leg]] == sorted(swing):
            k1 = int(self._schedule_lists.run_end[k0][swing[0]])
            late = (info.t0 + k0 * info.dt - t) <= WALK_LINE_FROM * (k1 + 1 - k0) * info.dt
            if late and k1 >= k0 and all(info.stance[j, leg] for j in range(k, k0) for leg in legs):
                g = -float(GRAVITY[2])
                radius = self._foot_radius if self._gains.landing_rolling_feet else 0.0
                stance = np.array(
                    [(p[0], p[1], float(self._height_at(p[0], p[1]))) for p in p_feet[legs]]
                )
                cs, vs, _ = point_foot_stance(
                    c,
                    c_dot,
                    stance,
                    info.com_acceleration[k:k0],
                    info.dt,
                    g,
                    step=WALK_STANCE_STEP,
                    skip=t - (info.t0 + k * info.dt),
                    foot_radius=radius,
                )
                solve = landing_line_offset(
                    cs[-1],
                    vs[-1],
                    info.foot[k0, sorted(swing)],
                    info.com_acceleration[k0 : k1 + 1],
                    info.dt,
                    info.com_velocity[k1 + 1],
                    max_offset,
                    g,
                    None if self._flat else self._terrain_height,
                    foot_radius=radius,
                    step=WALK_STANCE_STEP,
                )
                out = solve.offset * solve.normal
                self.walk_line_solves.append((t, solve.offset, solve.converged))
        self._walk_line = (info, list(swing), out)
        return out

    def _swing_target(self, info, k, leg, t, t0, p0, shift) -> tuple[np.ndarray, np.ndarray]:
        """Desired position and velocity of a swing foot's sphere centre [m, m/s], for a
        swing that left contact point p0 at time t0 (`quadruped.swing_point` and its
        feed-forward velocity, in floats)."""
        r = self._foot_radius
        if info is None:
            return p0 + (0.0, 0.0, r), np.zeros(3)
        kn = int(self._swing_next[leg])
        if kn >= 0:
            x1, y1, z1 = info.foot[kn, leg].tolist()
            t1 = info.t0 + kn * info.dt
        else:
            x1, y1, z1 = info.final_foot[leg].tolist()
            t1 = info.t_end
        x1 += shift[0]
        y1 += shift[1]
        for px, py, radius in self._pillars:
            # A landing point inside a pillar (the foothold feedback's shift, or a
            # foothold that keeps only the pair's midpoint out) is pushed out radially.
            dx, dy = x1 - px, y1 - py
            rr = math.hypot(dx, dy)
            if rr < radius:
                ux, uy = (dx / rr, dy / rr) if rr > 1e-9 else (1.0, 0.0)
                x1, y1 = px + radius * ux, py + radius * uy
        if not self._flat:
            z1 = self._height_at(x1, y1)
        x0, y0, z0 = p0.tolist()
        h = self._swing_apex(info, k, kn)
        duration = max(t1 - t0, 1e-3)
        s = min(max((t - t0) / duration, 0.0), 1.0)
        # swing_point(p0, p1, s, h, f_terr) + r ẑ.
        sigma = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        x, y = x0 + sigma * (x1 - x0), y0 + sigma * (y1 - y0)
        z_top = max(z0, z1) + h
        z_from = z0 if s <= 0.5 else z1
        lift = math.sin(math.pi * s)
        z = max(z_from + (z_top - z_from) * lift, self._height_at(x, y) + h * lift) + r
        held = sigma
        if not self._flat and 0.0 < s < 1.0:
            # Held off higher ground (a step's riser) until the foot is above it.
            clearance = self._gains.swing_edge_clearance
            bottom = z - r
            if self._gains.swing_edge_measured:
                bottom = min(bottom, float(self._p_feet[leg, 2]) - r)
            held = edge_clearance_progress(
                x0, y0, x1, y1, sigma, bottom, clearance * lift, r + clearance, self._height_at
            )
            if held < sigma:
                x, y = x0 + held * (x1 - x0), y0 + held * (y1 - y0)
                self._edge_held[leg] = True
        if self._reaching[leg]:
            # Late touchdown: reach down until the foot meets the ground.
            z -= self._gains.touchdown_reach
        # Feed-forward velocity of the arc (its terrain clamp ignored).
        vx = vy = vz = 0.0
        if s < 1.0:
            ds_dt = 1.0 / duration
            rate = 30.0 * s * s * (1.0 - s) ** 2 * ds_dt
            if held == sigma:
                vx, vy = rate * (x1 - x0), rate * (y1 - y0)
            vz = (z_top - z_from) * math.pi * math.cos(math.pi * s) * ds_dt
        if self._pillars and 0.0 < s < 1.0:
            p1 = np.array([x1, y1, z1])
            bump, n = obstacle_detour(p0, p1, self._pillars, self._gains.swing_max_detour)
            if bump > 0.0:
                side = bump * math.sin(math.pi * s)
                x, y = x + side * n[0], y + side * n[1]
                rate = bump * math.pi * math.cos(math.pi * s) / duration
                vx, vy = vx + rate * n[0], vy + rate * n[1]
        return np.array([x, y, z]), np.array([vx, vy, vz])
