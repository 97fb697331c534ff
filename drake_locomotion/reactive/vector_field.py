"""The attraction vector field of Sec. 4 (Eq. 22-25, Figs. 5-6), in pure numpy.

The long-term CoM trajectory is projected on the x-y plane (the paper ignores the height,
which terrain and gait dictate) and seen as a polyline through its knots. A CoM position
p_k is located on it by the foot p̃^ref_k of the perpendicular (`ReferencePath.project`);
the desired velocity is the reference velocity there plus a convergence velocity that
pulls the CoM back toward the path.

Sign conventions (used throughout):
- The path frame at a point is (t, n): t the unit tangent in the direction of travel, n
  the unit *left* normal, n = R(+90°) t, so t = (1, 0) gives n = (0, 1).
- The deviation ε is the signed lateral offset of p from the foot, ε = n · (p - p̃^ref):
  positive on the left of the path, negative on the right (Sec. 4: "the y-coordinates on
  the left side ... are defined as positive").
- The convergence velocity v^cov is the signed component along n of the correction
  velocity. It always points back to the path: v^cov = -sign(ε) v_C min(|ε|/d, 1)^κ, so
  v^cov < 0 for ε > 0. The paper writes Eq. (23) as v_C (ε/d)^κ and subtracts it in
  Eq. (24); here the sign is folded into v^cov, so Eq. (24) reads ε_{k,i} = ε_{k,i-1} +
  v^cov_{k,i-1} T, which is the paper's ε_{k,i-1} - v_C (ε_{k,i-1}/d)^κ T.
"""

from __future__ import annotations

import bisect
import math
import typing
from dataclasses import dataclass

import numpy as np

if typing.TYPE_CHECKING:
    from drake_locomotion.scenario import VectorField

# Segments shorter than this are stationary stretches of the path and are skipped [m].
_MIN_SEGMENT_LENGTH = 1e-9
# Tolerance on the segment parameter u ∈ [0, 1] that tells a vertex from the inside [-].
_VERTEX_TOLERANCE = 1e-12


def _left_normal(tangent: np.ndarray) -> np.ndarray:
    """n = R(+90°) t, the unit left normal of a unit tangent."""
    return np.array([-tangent[1], tangent[0]])


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    """The z component of a × b for planar vectors."""
    return float(a[0] * b[1] - a[1] * b[0])


@dataclass(frozen=True)
class VectorFieldParams:
    """The constants of Eq. (23), validated."""

    # Largest (saturated) convergence speed v_C [m/s], >= 0.
    convergence_speed: float
    # Convergence ratio κ >= 1 [-].
    convergence_ratio: float
    # Convergence space half-width d > 0 [m]; |ε| > d is outside the convergence space.
    convergence_distance: float

    def __post_init__(self) -> None:
        if not self.convergence_speed >= 0.0:
            raise ValueError(f"convergence_speed must be >= 0, got {self.convergence_speed}")
        if not self.convergence_ratio >= 1.0:
            raise ValueError(f"convergence_ratio must be >= 1, got {self.convergence_ratio}")
        if not self.convergence_distance > 0.0:
            raise ValueError(f"convergence_distance must be > 0, got {self.convergence_distance}")

    @classmethod
    def from_config(cls, config: VectorField) -> VectorFieldParams:
        """From the scenario's `VectorField` node."""
        return cls(
            convergence_speed=float(config.convergence_speed),
            convergence_ratio=float(config.convergence_ratio),
            convergence_distance=float(config.convergence_distance),
        )


@dataclass(frozen=True, eq=False)
class Projection:
    """Where a point p lies with respect to the reference path, in the x-y plane.

    Always p = foot + eps · normal + along_error · tangent.
    """

    # The foot p̃^ref of the perpendicular: the closest point of the path (in the
    # search window) [m], shape (2,).
    foot: np.ndarray
    # Arc length s of the foot along the path from its start [m].
    arc_length: float
    # Time on the reference trajectory at the foot [s]; at a stationary stretch the
    # latest time, when the reference leaves the point.
    time: float
    # Reference velocity ṽ^ref at the foot, linear between knots in time [m/s], (2,).
    reference_velocity: np.ndarray
    # Unit tangent t of the path at the foot, direction of travel [-], (2,).
    tangent: np.ndarray
    # Unit left normal n = R(+90°) t [-], (2,).
    normal: np.ndarray
    # Signed deviation ε = n · (p - foot), > 0 on the left [m].
    eps: float
    # Signed t · (p - foot) [m]: > 0 beyond the path end, < 0 before its start (or
    # beyond / before the search window); 0 when the foot is a true perpendicular foot.
    along_error: float


@dataclass(frozen=True, eq=False)
class ReferenceSample:
    """The reference trajectory at one time, in the x-y plane."""

    # The sample time, clamped to the trajectory's time span [s].
    time: float
    # Reference position [m], (2,).
    position: np.ndarray
    # Reference velocity ṽ^ref [m/s], (2,).
    velocity: np.ndarray
    # Unit tangent of the path at that point [-], (2,); on a stationary stretch, the
    # tangent of the next moving segment (of the previous one at the end).
    tangent: np.ndarray
    # Unit left normal [-], (2,).
    normal: np.ndarray
    # Arc length along the path [m].
    arc_length: float


class ReferencePath:
    """The long-term CoM trajectory as an x-y polyline through its knots.

    Positions are linear in time between knots; so is the velocity (the optimizer's knot
    velocities, not the polyline's secants). Zero-length segments (the reference standing
    still) carry time but no arc length, and are skipped by the projection.
    """

    def __init__(self, times: np.ndarray, positions: np.ndarray, velocities: np.ndarray) -> None:
        """`times` (N+1,) [s] strictly increasing; `positions` (N+1, 3) [m] and
        `velocities` (N+1, 3) [m/s] of the CoM at the knots (only x and y are used; 2
        columns are accepted too)."""
        times = np.asarray(times, dtype=float)
        positions = np.asarray(positions, dtype=float)
        velocities = np.asarray(velocities, dtype=float)
        if times.ndim != 1 or times.size < 2:
            raise ValueError(f"times must have shape (N+1,), N >= 1; got {times.shape}")
        count = times.size
        for name, array in (("positions", positions), ("velocities", velocities)):
            if array.ndim != 2 or array.shape[0] != count or array.shape[1] not in (2, 3):
                raise ValueError(
                    f"{name} must have shape ({count}, 3) or ({count}, 2); got {array.shape}"
                )
        if not np.all(np.isfinite(times)) or not np.all(np.diff(times) > 0.0):
            raise ValueError("times must be finite and strictly increasing")
        if not (np.all(np.isfinite(positions)) and np.all(np.isfinite(velocities))):
            raise ValueError("positions and velocities must be finite")

        self._times = times.copy()
        self._positions = positions[:, :2].copy()
        self._velocities = velocities[:, :2].copy()
        deltas = np.diff(self._positions, axis=0)
        lengths = np.linalg.norm(deltas, axis=1)
        self._moving = lengths > _MIN_SEGMENT_LENGTH
        if not np.any(self._moving):
            raise ValueError("the reference path has zero length in x-y")
        self._lengths = np.where(self._moving, lengths, 0.0)
        self._deltas = np.where(self._moving[:, None], deltas, 0.0)
        safe = np.where(self._moving, lengths, 1.0)
        self._tangents = np.where(self._moving[:, None], deltas / safe[:, None], 0.0)
        self._arc_lengths = np.concatenate([[0.0], np.cumsum(self._lengths)])
        moving_indices = np.flatnonzero(self._moving)
        self._first_moving = int(moving_indices[0])
        self._last_moving = int(moving_indices[-1])
        for array in (
            self._times,
            self._positions,
            self._velocities,
            self._arc_lengths,
        ):
            array.setflags(write=False)
        # `velocity_and_normal`'s tables as Python floats: the knot times and
        # velocities, and per segment the left normal `sample` gives there.
        self._times_of = self._times.tolist()
        self._velocities_of = self._velocities.tolist()
        self._normal_of = []
        for segment in range(count - 1):
            tangent_segment = self._next_moving(segment)
            if tangent_segment is None:
                tangent_segment = self._previous_moving(segment)
            tx, ty = self._tangents[tangent_segment].tolist()
            self._normal_of.append((-ty, tx))

    @property
    def times(self) -> np.ndarray:
        """Knot times (N+1,) [s], read-only."""
        return self._times

    @property
    def positions_xy(self) -> np.ndarray:
        """Knot positions (N+1, 2) [m], read-only."""
        return self._positions

    @property
    def velocities_xy(self) -> np.ndarray:
        """Knot velocities (N+1, 2) [m/s], read-only."""
        return self._velocities

    @property
    def knot_arc_lengths(self) -> np.ndarray:
        """Arc length at each knot (N+1,) [m], read-only."""
        return self._arc_lengths

    @property
    def length(self) -> float:
        """Total x-y arc length L [m]."""
        return float(self._arc_lengths[-1])

    def _next_moving(self, segment: int) -> int | None:
        """The first moving segment at or after `segment`, if any."""
        later = np.flatnonzero(self._moving[segment:])
        return segment + int(later[0]) if later.size else None

    def _previous_moving(self, segment: int) -> int | None:
        """The last moving segment at or before `segment`, if any."""
        earlier = np.flatnonzero(self._moving[: segment + 1])
        return int(earlier[-1]) if earlier.size else None

    def sample(self, time: float) -> ReferenceSample:
        """The reference at `time` [s], clamped to [times[0], times[-1]]."""
        t = float(np.clip(time, self._times[0], self._times[-1]))
        segment = int(np.searchsorted(self._times, t, side="right")) - 1
        segment = min(max(segment, 0), self._times.size - 2)
        duration = self._times[segment + 1] - self._times[segment]
        fraction = (t - self._times[segment]) / duration
        position = self._positions[segment] + fraction * (
            self._positions[segment + 1] - self._positions[segment]
        )
        velocity = self._velocities[segment] + fraction * (
            self._velocities[segment + 1] - self._velocities[segment]
        )
        tangent_segment = self._next_moving(segment)
        if tangent_segment is None:
            tangent_segment = self._previous_moving(segment)
        tangent = self._tangents[tangent_segment].copy()
        return ReferenceSample(
            time=t,
            position=position,
            velocity=velocity,
            tangent=tangent,
            normal=_left_normal(tangent),
            arc_length=float(self._arc_lengths[segment] + fraction * self._lengths[segment]),
        )

    def velocity_and_normal(self, time: float) -> tuple[float, float, float, float]:
        """`sample(time)`'s velocity and normal as floats (vx, vy, nx, ny), the same
        numbers (numpy's elementwise arithmetic on the knots, in floats) [m/s, -]."""
        times = self._times_of
        t = min(max(float(time), times[0]), times[-1])
        segment = bisect.bisect_right(times, t) - 1
        segment = min(max(segment, 0), len(times) - 2)
        fraction = (t - times[segment]) / (times[segment + 1] - times[segment])
        (vx0, vy0), (vx1, vy1) = self._velocities_of[segment], self._velocities_of[segment + 1]
        nx, ny = self._normal_of[segment]
        return vx0 + fraction * (vx1 - vx0), vy0 + fraction * (vy1 - vy0), nx, ny

    def project(
        self,
        p_xy: np.ndarray,
        hint_arc_length: float | None = None,
        search_window: float | None = None,
    ) -> Projection:
        """The foot of the perpendicular from `p_xy` [m] on the path.

        The foot is the closest point of the path over all moving segments whose arc
        length s lies in [hint_arc_length, hint_arc_length + search_window] (defaults: 0
        and the whole path). Passing the previous projection's arc length as the hint
        makes the projection move forward monotonically in a control loop, so that a
        path looping back near itself, or a robot near the start, is not mislocated.
        Ties go to the smallest s.

        The tangent at the foot is the segment's. When the foot is an interior vertex
        (p in the outer wedge of a corner), the normal is along ±(p - foot), so that
        ε = ±|p - foot| and tangent and ε vary continuously around the corner. At the
        ends of the path (and of the window) the foot is clamped and the end segment's
        tangent is kept: ε is the lateral offset and `along_error` the offset along it.
        """
        p = np.asarray(p_xy, dtype=float).reshape(-1)[:2]
        if p.size != 2 or not np.all(np.isfinite(p)):
            raise ValueError(f"p_xy must be a finite (x, y); got {p_xy!r}")
        total = self.length
        low = 0.0 if hint_arc_length is None else float(hint_arc_length)
        low = min(max(low, 0.0), total)
        if search_window is None:
            high = total
        else:
            if not search_window >= 0.0:
                raise ValueError(f"search_window must be >= 0, got {search_window}")
            high = min(low + float(search_window), total)

        starts = self._arc_lengths[:-1]
        lengths = np.where(self._moving, self._lengths, 1.0)
        u_low = np.clip((low - starts) / lengths, 0.0, 1.0)
        u_high = np.clip((high - starts) / lengths, 0.0, 1.0)
        in_window = (
            self._moving
            & (starts <= high + _VERTEX_TOLERANCE)
            & (starts + self._lengths >= low - _VERTEX_TOLERANCE)
        )
        offsets = p - self._positions[:-1]
        u = np.einsum("ij,ij->i", offsets, self._deltas) / lengths**2
        u = np.minimum(np.maximum(u, u_low), u_high)
        feet = self._positions[:-1] + u[:, None] * self._deltas
        distances = np.where(in_window, np.linalg.norm(p - feet, axis=1), np.inf)
        segment = int(np.argmin(distances))
        u_foot = float(u[segment])
        foot = feet[segment].copy()
        arc_length = float(starts[segment] + u_foot * self._lengths[segment])

        # A foot at the end of a segment is re-expressed at the start of the next moving
        # one, so that a stationary stretch there resolves to its latest time.
        next_segment = self._next_moving(segment + 1) if segment < self._last_moving else None
        at_vertex_end = u_foot >= 1.0 - _VERTEX_TOLERANCE and next_segment is not None
        if at_vertex_end:
            incoming, outgoing = segment, next_segment
            foot = self._positions[outgoing].copy()
            arc_length = float(self._arc_lengths[outgoing])
        elif u_foot <= _VERTEX_TOLERANCE and segment > self._first_moving:
            incoming, outgoing = self._previous_moving(segment - 1), segment
        else:
            incoming = outgoing = None

        tangent = self._tangents[segment].copy()
        if incoming is not None:
            inside_window = low + _VERTEX_TOLERANCE < arc_length < high - _VERTEX_TOLERANCE
            if inside_window:
                tangent = self._vertex_tangent(
                    p - foot, self._tangents[incoming], self._tangents[outgoing]
                )
            elif arc_length + _VERTEX_TOLERANCE >= high:
                tangent = self._tangents[incoming].copy()
            else:
                tangent = self._tangents[outgoing].copy()
        normal = _left_normal(tangent)
        time = self._time_at(segment, u_foot, at_vertex_end, next_segment)
        reference = self.sample(time)
        return Projection(
            foot=foot,
            arc_length=arc_length,
            time=time,
            reference_velocity=reference.velocity,
            tangent=tangent,
            normal=normal,
            eps=float(normal @ (p - foot)),
            along_error=float(tangent @ (p - foot)),
        )

    def _time_at(
        self, segment: int, u_foot: float, at_vertex_end: bool, next_segment: int | None
    ) -> float:
        """The reference time at parameter u of a moving segment; at a vertex followed
        by a stationary stretch, the time the reference leaves the point."""
        if at_vertex_end:
            return float(self._times[next_segment])
        if u_foot >= 1.0 - _VERTEX_TOLERANCE and segment == self._last_moving:
            return float(self._times[-1])
        return float(
            self._times[segment] + u_foot * (self._times[segment + 1] - self._times[segment])
        )

    @staticmethod
    def _vertex_tangent(
        offset: np.ndarray, incoming: np.ndarray, outgoing: np.ndarray
    ) -> np.ndarray:
        """The tangent at a corner foot: perpendicular to offset = p - foot, on the
        side of p; the bisector when p is on the corner."""
        distance = float(np.linalg.norm(offset))
        bisector = incoming + outgoing
        if np.linalg.norm(bisector) < _VERTEX_TOLERANCE:
            bisector = incoming
        bisector = bisector / np.linalg.norm(bisector)
        if distance < _MIN_SEGMENT_LENGTH:
            return bisector
        direction = offset / distance
        side = _cross(incoming, direction) + _cross(outgoing, direction)
        if abs(side) < _VERTEX_TOLERANCE:
            side = _cross(incoming, direction)
        normal = direction if side >= 0.0 else -direction
        return np.array([normal[1], -normal[0]])


def outside_convergence_space(eps: float, params: VectorFieldParams) -> bool:
    """|ε| > d: the CoM left the convergence space (Fig. 6); the paper halts the robot
    and re-plans the long-term trajectory from the current state."""
    return abs(float(eps)) > params.convergence_distance


def halted_may_replan(
    speed: float,
    halted_for: float,
    stop_speed: float,
    moving_after: float | None,
    standing: bool = True,
    landed: bool = False,
) -> bool:
    """Whether a halted robot is re-planned now: once its horizontal CoM speed [m/s] is
    below `stop_speed`, or, with `moving_after` (mpc.replan_moving_after) [s], once it
    has been halted that long (`halted_for`) whatever its speed, while it is
    `standing` (the MPC's step in stance, not in its last sample nor in a flight: a
    plan starts in stance, and from a CoM rising off the ground none is feasible), or
    whatever its speed when it has just `landed` (mpc.replan_at_landing: a gait with
    flights cannot stop between them, so the re-plan starts from the stance after a
    touchdown). The paper halts and re-plans from the current state; a robot that
    cannot stop (between flights, or with every MPC period failing) would otherwise
    never be re-planned."""
    if speed < stop_speed or landed:
        return True
    return moving_after is not None and halted_for >= float(moving_after) and standing


def convergence_velocity_eq23(eps: float, params: VectorFieldParams) -> float:
    """Eq. (23): v^cov = -sign(ε) v_C min(|ε|/d, 1)^κ [m/s].

    The signed component along the left normal n of the velocity that pulls the CoM back
    to the path: negative for ε > 0 (left of the path), positive for ε < 0, zero on the
    path. The paper's v_C (ε/d)^κ gives the magnitude; it is saturated at v_C for |ε| >= d
    (outside the convergence space, see `outside_convergence_space`).
    """
    eps = float(eps)
    if eps == 0.0:
        return 0.0
    ratio = min(abs(eps) / params.convergence_distance, 1.0)
    magnitude = params.convergence_speed * ratio**params.convergence_ratio
    return -math.copysign(magnitude, eps)


def desired_velocity_eq22(
    path: ReferencePath,
    p_xy: np.ndarray,
    params: VectorFieldParams,
    hint: float | None = None,
    *,
    search_window: float | None = None,
) -> tuple[np.ndarray, Projection]:
    """Eq. (22): ṽ_k = ṽ^ref_k + v^cov_k n at the current instant (i = 0).

    ṽ^ref_k is the reference velocity at the foot of the perpendicular from p_k = p_xy
    [m], n the left normal there, v^cov_k from Eq. (23). `hint` and `search_window` are
    passed to `ReferencePath.project` as hint_arc_length and search_window [m].
    Returns the desired x-y velocity (2,) [m/s] and the projection.
    """
    projection = path.project(p_xy, hint_arc_length=hint, search_window=search_window)
    v_cov = convergence_velocity_eq23(projection.eps, params)
    velocity = projection.reference_velocity + v_cov * projection.normal
    return velocity, projection


def desired_velocity_sequence_eq24_25(
    path: ReferencePath,
    p_xy: np.ndarray,
    horizon_samples: int,
    dt: float,
    params: VectorFieldParams,
    hint: float | None = None,
    *,
    search_window: float | None = None,
) -> tuple[np.ndarray, np.ndarray, Projection]:
    """Eq. (24-25): the desired velocities ṽ_{k,i}, i = 1..n̂, over the MPC horizon.

    Eq. (24), with ε_{k,0} = ε_k of the projection and T = dt [s]:
        ε_{k,i} = ε_{k,i-1} + v^cov_{k,i-1} T,   v^cov_{k,i} = Eq. (23) of ε_{k,i}
    (v^cov signed along the left normal, see the module docstring, so |ε| decreases).
    If a step would carry ε across the path (v_C T large against d), ε_{k,i} is set to 0
    instead of overshooting, a guard that the exact, continuous-time solution satisfies.
    Eq. (25): ṽ_{k,i} = ṽ^ref(τ_i) + v^cov_{k,i} n(τ_i), τ_i = (time at the foot) + i T,
    with the reference velocity and the left normal of the reference at τ_i (clamped to
    the end of the trajectory).

    Returns velocities (n̂, 2) [m/s], ε_{k,1..n̂} (n̂,) [m] and the projection of p_xy.
    """
    if horizon_samples < 0:
        raise ValueError(f"horizon_samples must be >= 0, got {horizon_samples}")
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    projection = path.project(p_xy, hint_arc_length=hint, search_window=search_window)
    velocities = np.zeros((horizon_samples, 2))
    eps_sequence = np.zeros(horizon_samples)
    eps = projection.eps
    v_cov = convergence_velocity_eq23(eps, params)
    for i in range(1, horizon_samples + 1):
        next_eps = eps + v_cov * dt
        if next_eps * eps < 0.0:
            next_eps = 0.0
        eps = next_eps
        v_cov = convergence_velocity_eq23(eps, params)
        vx, vy, nx, ny = path.velocity_and_normal(projection.time + i * dt)
        eps_sequence[i - 1] = eps
        velocities[i - 1] = (vx + v_cov * nx, vy + v_cov * ny)
    return velocities, eps_sequence, projection
