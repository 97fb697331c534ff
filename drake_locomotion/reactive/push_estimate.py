"""The MPC's estimate of a push from its own measurements (a mixin of `Mpc`,
scenario.MpcPushEstimate): the velocity change over the last control period that the
applied c̈ does not explain, low-passed and bounded, and its fading prediction over the
horizon's samples."""

from __future__ import annotations

import numpy as np

from drake_locomotion.reactive.mpc_state import MpcState


class PushEstimate:
    """Push-estimate methods of `Mpc` (`self.dt`, `self.push_estimate` its config)."""

    def _predicted_push(self, state: MpcState, num_samples: int) -> np.ndarray:
        """The push estimate over the horizon's samples, fading as exp(-t_k / τ) from
        the sample's midpoint t_k, shape (N, 3) [m/s²]."""
        estimate = np.zeros(3) if state.push_estimate is None else state.push_estimate
        return self._push_fade(num_samples) * np.asarray(estimate, dtype=float)[None, :]

    def _push_fade(self, num_samples: int) -> np.ndarray:
        """exp(-t_k / τ) at the midpoints t_k of `num_samples` samples, shape (N, 1),
        kept per (N, dt, τ) (the same numbers every period; read-only)."""
        key = (num_samples, self.dt, self.push_estimate.fade_time)
        kept = self.__dict__.setdefault("_push_fades", {})
        fade = kept.get(key)
        if fade is None:
            t_mid = (np.arange(num_samples) + 0.5) * self.dt
            fade = np.exp(-t_mid / self.push_estimate.fade_time)[:, None]
            fade.flags.writeable = False
            kept[key] = fade
        return fade

    def _push_estimate(self, state: MpcState, t: float, v) -> np.ndarray:
        """ê after the measurement ċ(t) (scenario.MpcPushEstimate): the part of the
        velocity change over the last period that the c̈ applied then does not explain,
        horizontal, low-passed with the gain β and bounded [m/s²]. Zero before the
        second period; held when the last period was not one control period long."""
        config = self.push_estimate
        estimate = np.zeros(3) if state.push_estimate is None else state.push_estimate
        if config.gain == 0 or state.measured is None:
            return estimate
        t_last, v_last, applied = state.measured
        elapsed = t - t_last
        if not 0.5 * self.dt < elapsed < 1.5 * self.dt:
            return estimate
        residual = (np.asarray(v, dtype=float) - v_last) / elapsed - applied
        residual[2] = 0.0  # pushes are horizontal; the height is the contact's to hold
        new = estimate + config.gain * (residual - estimate)
        limit = config.max_acceleration
        return np.clip(new, -limit, limit)
