"""The swing foot's target of the whole-body controller (`QuadrupedController` step 6):
the quintic arc of `quadruped.swing_point` from the lift-off point to the next foothold,
in floats, held off a step's riser and bent round pillars (`control.swing`)."""

from __future__ import annotations

import math

import numpy as np

from drake_locomotion.control.swing import edge_clearance_progress, obstacle_detour


class SwingTargets:
    """`QuadrupedController`'s swing-foot target (a mixin: it reads the controller's
    foot radius, pillars, terrain and gains)."""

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
            held = edge_clearance_progress(
                x0, y0, x1, y1, sigma, z - r, clearance * lift, r + clearance, self._height_at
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
