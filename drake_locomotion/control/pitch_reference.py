"""The torso's pitch reference in a stance whose target pitch is not level (pure numpy):
a quintic from the pitch and pitch rate the stance starts with to the target, at rest,
within a given time, so that the attitude controller can follow it with a feed-forward
rate and acceleration instead of closing the whole error by feedback.

With the attitude PD on the whole robot's angular momentum (K_R = 300 N·m/rad, K_L I_yy
= 60 · 3.74 N·m·s/rad for the built-in robot) the pitch error decays with its slow pole
at about 1.4 rad/s (0.7 s): a straddling stance of 0.3-0.4 s closes a third of it. A
reference reached within the stance, its rate damped against and its acceleration
given as a moment, leaves the feedback only the tracking error.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PitchRamp:
    """A quintic pitch reference θ(t), t0 <= t <= t0 + duration: from θ0 with rate ω0 and
    zero acceleration to θ1 with zero rate and acceleration; θ1 after it [rad, s]."""

    t0: float
    duration: float
    theta0: float
    rate0: float
    theta1: float

    def sample(self, t: float) -> tuple[float, float, float]:
        """(θ, θ̇, θ̈) at time t [rad, rad/s, rad/s²]: with s = (t - t0) / T,

            θ = θ0 + ω0 T s + a3 s³ + a4 s⁴ + a5 s⁵,

        the quintic through θ(0) = θ0, θ̇(0) = ω0, θ̈(0) = 0, θ(T) = θ1, θ̇(T) = θ̈(T)
        = 0 (`_end_coefficients`); before t0 its start, after t0 + T its end."""
        T = self.duration
        if T <= 0.0 or t >= self.t0 + T:
            return self.theta1, 0.0, 0.0
        s = max(0.0, (t - self.t0) / T)
        a0, a1 = self.theta0, self.rate0 * T
        a3, a4, a5 = _end_coefficients(self.theta1 - a0 - a1, a1)
        th = a0 + s * (a1 + s * s * (a3 + s * (a4 + s * a5)))
        dth = a1 + s * s * (3.0 * a3 + s * (4.0 * a4 + s * 5.0 * a5))
        ddth = s * (6.0 * a3 + s * (12.0 * a4 + s * 20.0 * a5))
        return th, dth / T, ddth / (T * T)


def _end_coefficients(d: float, a1: float) -> tuple[float, float, float]:
    """(a3, a4, a5) with a3 + a4 + a5 = d, 3 a3 + 4 a4 + 5 a5 = -a1 and 6 a3 + 12 a4 +
    20 a5 = 0 (the quintic's end at rest, in s)."""
    # The a1 = 0 part is the minimum-jerk 10 s³ - 15 s⁴ + 6 s⁵ times d.
    a3 = 10.0 * d + 4.0 * a1
    a4 = -15.0 * d - 7.0 * a1
    a5 = 6.0 * d + 3.0 * a1
    return a3, a4, a5
