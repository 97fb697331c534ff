"""The whole-body stance QP: the contact force of every stance foot, chosen once per
control tick so that their sum and moment realize the wanted wrench on the CoM (the
MPC's force and the torso's attitude moment) within each foot's friction pyramid about
the terrain normal, its normal force bounds and its leg's torque limits (pure numpy +
PIQP; every robot quantity is an argument).

With f = (f_1, ..., f_n) ∈ R^{3n} the forces the ground puts on the stance feet at
contact points p_i, r_i = p_i - c:

    min_f  (A f - w)ᵀ W (A f - w) + α ‖f‖² + β ‖f - f_ref‖²
    A = [[I, ..., I], [[r_1]×, ..., [r_n]×]],  w = (f_d, M_d)        (wrench, 6 rows)
    s.t.   |f_i·t_ik| ≤ μ' f_i·n_i,  k = 1, 2                       (friction pyramid)
           f_min ≤ f_i·n_i ≤ f_max                                    (normal force)
           u_min,i ≤ b_i - J_iᵀ f_i ≤ u_max,i                         (torque limits)

n_i the unit terrain normal, t_i1, t_i2 an orthonormal tangent basis, μ' = margin · μ;
J_i (3 x m_i) the translational Jacobian of contact point i with respect to its leg's
joint velocities, b_i the leg's torque without contact (gravity compensation): in
statics the leg's joints hold u_i = b_i - J_iᵀ f_i (the ground pushes the foot with
f_i). The stance feet do not move: no acceleration enters; the wrench is met exactly
when the constraints allow it and in the W-weighted least-squares sense otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dposv

# PIQP, imported at the first QP solve.
piqp = None


@dataclass(frozen=True)
class StanceQpWeights:
    """Weights and bounds of the stance QP (the forces in N, moments in N·m)."""

    # W's diagonal on the force rows (x, y, z) [1/N²] and on the moment rows [1/(N·m)²].
    force_weight: tuple = (1.0, 1.0, 1.0)
    moment_weight: tuple = (10.0, 10.0, 10.0)
    # α: Tikhonov regularization of the forces, it picks the least-norm split among
    # those that meet the wrench [1/N²].
    regularization: float = 1e-4
    # β: pull toward a reference split (e.g. the last tick's forces) [1/N²].
    reference_weight: float = 0.0
    # Fraction of μ the pyramid allows [-] (the pyramid is inscribed in the cone for
    # margin ≤ 1/√2).
    friction_margin: float = 0.7
    # Normal force bounds of a stance foot [N].
    min_normal_force: float = 5.0
    max_normal_force: float = 1500.0


@dataclass
class StanceForces:
    """The QP's answer."""

    # Per stance foot, the force the ground puts on it (n, 3) [N].
    forces: np.ndarray
    # "solved", or PIQP's status when it failed (the forces are then the fallback's).
    status: str
    # The contact points (n, 3) and the point c the moment is taken about [m].
    points: np.ndarray
    c: np.ndarray

    @property
    def net_force(self) -> np.ndarray:
        """The forces' resultant [N] (computed when asked: the controller does not)."""
        return self._net()[:3]

    @property
    def net_moment(self) -> np.ndarray:
        """Their moment about c [N·m]."""
        return self._net()[3:]

    def _net(self) -> np.ndarray:
        return wrench_matrix(self.points, self.c) @ self.forces.reshape(-1)


def tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """An orthonormal pair (t1, t2) perpendicular to the unit `normal`, t1 in the
    normal's x-z plane (along +x on flat ground)."""
    nx, ny, nz = (float(v) for v in normal)
    norm = (nz * nz + nx * nx) ** 0.5
    if norm < 1e-9:  # normal along ±y
        t1 = np.array([1.0, 0.0, 0.0])
    else:
        t1 = np.array([nz / norm, 0.0, -nx / norm])
    # n × t1, written out (np.cross costs more than the rest of this function).
    t2 = np.array([ny * t1[2], nz * t1[0] - nx * t1[2], -ny * t1[0]])
    return t1, t2 / (t2 @ t2) ** 0.5


def skew(r: np.ndarray) -> np.ndarray:
    """[r]×, the matrix of r × (.)."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


# Per foot count n: A's constant part (the identity blocks of the force rows) and the
# flat indices of its moment entries, in the order of _MOMENT_PICK (see wrench_matrix).
_WRENCH_TEMPLATES: dict[int, tuple[np.ndarray, np.ndarray]] = {}
# [r]× row by row: (3, c+1) = -r_z, (3, c+2) = r_y, (4, c) = r_z, (4, c+2) = -r_x,
# (5, c) = -r_y, (5, c+1) = r_x, c = 3i.
_MOMENT_PICK = np.array([2, 1, 2, 0, 1, 0])
_MOMENT_SIGN = np.array([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0])
_MOMENT_ROWS = np.array([3, 3, 4, 4, 5, 5])
_MOMENT_COLS = np.array([1, 2, 0, 2, 0, 1])


def _wrench_template(n: int) -> tuple[np.ndarray, np.ndarray]:
    template = _WRENCH_TEMPLATES.get(n)
    if template is None:
        A = np.zeros((6, 3 * n))
        cols = 3 * np.arange(n)
        for k in range(3):
            A[k, cols + k] = 1.0
        # (n, 6) flat indices: foot i's six entries.
        flat = _MOMENT_ROWS[None, :] * (3 * n) + cols[:, None] + _MOMENT_COLS[None, :]
        template = _WRENCH_TEMPLATES[n] = (A, flat.ravel())
    return template


def wrench_matrix(p: np.ndarray, c: np.ndarray) -> np.ndarray:
    """A (6 x 3n): the resultant force and moment about c of forces f_i at points p_i,
    (Σ f_i, Σ (p_i - c) × f_i) = A f."""
    r = np.asarray(p, dtype=float) - np.asarray(c, dtype=float)
    template, flat = _wrench_template(len(r))
    A = template.copy()
    # [r_i]× per foot, its six nonzero entries at once: entry k of foot i is
    # r_i[_MOMENT_PICK[k]] _MOMENT_SIGN[k].
    pick, sign = _moment_gather(len(r))
    A.reshape(-1)[flat] = r.reshape(-1)[pick] * sign
    return A


# Per foot count n: the flat indices into r (n, 3) of the moment entries, and their signs.
_MOMENT_GATHER: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _moment_gather(n: int) -> tuple[np.ndarray, np.ndarray]:
    gather = _MOMENT_GATHER.get(n)
    if gather is None:
        pick = (3 * np.arange(n)[:, None] + _MOMENT_PICK[None, :]).ravel()
        gather = _MOMENT_GATHER[n] = (pick, np.tile(_MOMENT_SIGN, n))
    return gather


def friction_pyramid_rows(normals: np.ndarray, mu: float) -> np.ndarray:
    """G (4n x 3n) with G f ≤ 0 the pyramid |f_i·t_ik| ≤ μ f_i·n_i, k = 1, 2."""
    n = len(normals)
    G = np.zeros((4 * n, 3 * n))
    for i, ni in enumerate(normals):
        t1, t2 = tangent_basis(ni)
        cols = slice(3 * i, 3 * i + 3)
        G[4 * i, cols] = t1 - mu * ni
        G[4 * i + 1, cols] = -t1 - mu * ni
        G[4 * i + 2, cols] = t2 - mu * ni
        G[4 * i + 3, cols] = -t2 - mu * ni
    return G


class StanceQp:
    """The stance QP of the module docstring on PIQP's dense solver, one solver object
    per stance count, set up once and then updated.

    Interior shortcut: the cost is strictly convex (α > 0), so when the unconstrained
    minimizer f* = H⁻¹ g of ½ fᵀ P f + qᵀ f (H = AᵀWA + (α + β) I, g = AᵀW w + β f_ref)
    meets every row, it is the QP's solution and PIQP is not called (a 3n x 3n solve
    and a check of the rows; on a trot in push_recovery every tick). Off by default
    (`ControllerGains.qp_shortcut`): without it every solve calls PIQP."""

    def __init__(self, weights: StanceQpWeights | None = None, *, shortcut: bool = False):
        self.weights = weights or StanceQpWeights()
        self.shortcut = bool(shortcut)
        self._solvers: dict[tuple, object] = {}
        # Per (stance count, row count): G, h_l, h_u, G's torque-block index and the
        # normals' rows they hold (`_rows_of_legs`).
        self._leg_rows: dict[tuple, list] = {}
        # The rows that depend on the normals and μ alone (pyramid and normal force),
        # with their bounds, by (normals, μ): on flat ground one entry per stance count.
        self._normal_rows: dict[tuple, tuple] = {}
        # The normals array of the last call, its μ and its rows (an array the caller
        # passes again unchanged skips the key).
        self._last_normal_rows: tuple = (None, None, None)
        # Per stance count: a wrench matrix A whose moment entries each solve rewrites
        # (A, its flat view, `wrench_matrix`'s indices and signs), and an F-ordered
        # array for PIQP's P.
        self._wrench_out: dict[int, tuple] = {}
        self._P_out: dict[int, np.ndarray] = {}
        w = self.weights
        self._W = np.concatenate([w.force_weight, w.moment_weight]).astype(float)
        self._wrench = np.zeros(6)
        # (α + β) I per variable count.
        self._ridge: dict[int, np.ndarray] = {}
        # Solves answered by the shortcut and by PIQP [-].
        self.shortcut_solves = 0
        self.piqp_solves = 0

    def _rows_of_normals(self, normals: np.ndarray, mu: float):
        """(G, lower, upper) of the friction pyramid and the normal force bounds."""
        last = self._last_normal_rows
        if normals is last[0] and mu == last[1]:  # the caller's array of last time
            return last[2]
        key = (normals.tobytes(), float(mu))
        rows = self._normal_rows.get(key)
        if rows is None:
            w = self.weights
            n = len(normals)
            G_norm = np.zeros((n, 3 * n))
            for i in range(n):
                G_norm[i, 3 * i : 3 * i + 3] = normals[i]
            G = np.vstack([friction_pyramid_rows(normals, w.friction_margin * mu), G_norm])
            lo = np.concatenate([np.full(4 * n, -np.inf), np.full(n, w.min_normal_force)])
            hi = np.concatenate([np.zeros(4 * n), np.full(n, w.max_normal_force)])
            if len(self._normal_rows) > 64:  # a terrain whose normals vary: keep it small
                self._normal_rows.clear()
            rows = self._normal_rows[key] = (G, lo, hi)
        self._last_normal_rows = (normals, mu, rows)
        return rows

    def solve(
        self,
        f_d: np.ndarray,
        M_d: np.ndarray,
        p: np.ndarray,
        normals: np.ndarray,
        c: np.ndarray,
        mu: float,
        *,
        jacobians: Sequence[np.ndarray] = (),
        bias: Sequence[np.ndarray] = (),
        effort: Sequence[np.ndarray] = (),
        f_ref: np.ndarray | None = None,
        fallback: np.ndarray | None = None,
    ) -> StanceForces:
        """The forces (n, 3) [N] on the stance feet at contact points `p` (n, 3) [m]
        with unit normals `normals` (n, 3), CoM `c` [m], friction coefficient `mu`,
        realizing (f_d [N], M_d [N·m] about c). Torque limits when `jacobians` are given:
        per foot J_i (3 x m_i), bias b_i (m_i) and effort limit (m_i) [N·m] of its leg's
        joints (or arrays (n, 3, m), (n, m), (n, m)). `f_ref` (n, 3): the reference
        split of the β term. `fallback` (n, 3): returned when PIQP fails (default: f_d
        split evenly)."""
        w = self.weights
        p = np.asarray(p, dtype=float)
        normals = np.asarray(normals, dtype=float)
        n = len(p)
        nx = 3 * n
        work = self._wrench_out.get(n)
        if work is None:
            A = wrench_matrix(p, c)
            flat, (pick, sign) = _wrench_template(n)[1], _moment_gather(n)
            work = self._wrench_out[n] = (A, A.reshape(-1), flat, pick, sign)
        else:  # `wrench_matrix` into the kept A: its moment entries
            A, A_flat, flat, pick, sign = work
            A_flat[flat] = (p - np.asarray(c, dtype=float)).reshape(-1)[pick] * sign
        wrench = self._wrench  # (f_d, M_d), written into the kept array
        wrench[:3] = f_d
        wrench[3:] = M_d
        AW = A.T * self._W
        ridge = self._ridge.get(nx)
        if ridge is None:
            ridge = self._ridge[nx] = (w.regularization + w.reference_weight) * np.eye(nx)
        H = AW @ A + ridge
        g = AW @ wrench
        if f_ref is not None and w.reference_weight > 0.0:
            g += w.reference_weight * np.asarray(f_ref, dtype=float).reshape(nx)
        G_n, lo_n, hi_n = self._rows_of_normals(normals, mu)
        if self.shortcut:
            # H is symmetric positive definite: LAPACK's Cholesky solve (numpy's solve
            # costs more in its checks than in the 3n x 3n solve).
            _, x, info = dposv(H, g)
            if info == 0 and self._meets_rows(x, G_n, lo_n, hi_n, jacobians, bias, effort):
                self.shortcut_solves += 1
                return StanceForces(x.reshape(n, 3), "solved", p, c)
        # P = 2 H, written into an F-ordered array (what PIQP takes, without a copy).
        P = self._P_out.get(nx)
        if P is None:
            P = self._P_out[nx] = np.zeros((nx, nx), order="F")
        np.multiply(H, 2.0, out=P)
        forces, label = self._solve_piqp(
            n, P, -2.0 * g, G_n, lo_n, hi_n, jacobians, bias, effort, f_d, fallback
        )
        return StanceForces(forces, label, p, c)

    @staticmethod
    def _meets_rows(x, G_n, lo_n, hi_n, jacobians, bias, effort) -> bool:
        """Whether forces `x` (3n) meet the pyramid, normal force and torque rows."""
        r = G_n @ x
        if not ((r >= lo_n) & (r <= hi_n)).all():
            return False
        if isinstance(jacobians, np.ndarray):  # (n, 3, m), with bias and effort (n, m)
            u = bias - np.einsum("ni,nij->nj", x.reshape(-1, 3), jacobians)
            return bool((np.abs(u) <= effort).all())
        for i, Ji in enumerate(jacobians):
            u = bias[i] - x[3 * i : 3 * i + 3] @ Ji
            if not (np.abs(u) <= effort[i]).all():
                return False
        return True

    def _rows_of_legs(self, n, G_n, lo_n, hi_n, jacobians, bias, effort):
        """(G, h_l, h_u) of the pyramid, normal force and torque rows for per-leg arrays
        `jacobians` (n, 3, m), `bias` and `effort` (n, m): written into arrays kept per
        row count (PIQP copies them), the rows of the normals only when they change."""
        m = jacobians.shape[2]
        n_rows = G_n.shape[0]
        key = (n, n_rows + n * m)
        work = self._leg_rows.get(key)
        if work is None:
            G = np.zeros((key[1], 3 * n), order="F")
            # Leg i's torque rows n_rows + i m + j hold -J_iᵀ[j, :] in columns 3i..3i+2:
            # J_i[col, j] goes to G[n_rows + i m + j, 3 i + col], in G's column-major
            # memory at (3 i + col) rows + n_rows + i m + j.
            i, col, j = np.meshgrid(np.arange(n), np.arange(3), np.arange(m), indexing="ij")
            index = ((3 * i + col) * key[1] + n_rows + i * m + j).ravel()
            h_l, h_u = np.empty(key[1]), np.empty(key[1])
            tails = (h_l[n_rows:].reshape(n, m), h_u[n_rows:].reshape(n, m))
            work = self._leg_rows[key] = [G, h_l, h_u, index, None, G.T.reshape(-1), tails]
        G, h_l, h_u, index, rows_of, G_flat, (low, high) = work
        if rows_of is not G_n:
            G[:n_rows] = G_n
            h_l[:n_rows] = lo_n
            h_u[:n_rows] = hi_n
            work[4] = G_n
        G_flat[index] = -jacobians.reshape(-1)
        np.subtract(-effort, bias, out=low)
        np.subtract(effort, bias, out=high)
        return G, h_l, h_u

    def _solve_piqp(self, n, P, q, G_n, lo_n, hi_n, jacobians, bias, effort, f_d, fallback):
        """The QP on PIQP's dense solver (one object per row count, updated): the
        forces (n, 3) and "solved" or PIQP's status."""
        global piqp
        if piqp is None:
            import piqp

        nx = 3 * n
        if isinstance(jacobians, np.ndarray) and jacobians.ndim == 3:
            G, h_l, h_u = self._rows_of_legs(n, G_n, lo_n, hi_n, jacobians, bias, effort)
        elif len(jacobians):
            m = [np.shape(Ji)[1] for Ji in jacobians]
            G = np.zeros((G_n.shape[0] + sum(m), nx), order="F")
            G[: G_n.shape[0]] = G_n
            row = G_n.shape[0]
            for i, Ji in enumerate(jacobians):
                G[row : row + m[i], 3 * i : 3 * i + 3] = -np.asarray(Ji, dtype=float).T
                row += m[i]
            e = np.concatenate(effort).astype(float)
            b = np.concatenate(bias).astype(float)
            h_l = np.concatenate([lo_n, -e - b])
            h_u = np.concatenate([hi_n, e - b])
        else:
            G, h_l, h_u = np.asfortranarray(G_n), lo_n, hi_n
        if not P.flags.f_contiguous:
            P = np.asfortranarray(P)
        key = (n, G.shape[0])
        solver = self._solvers.get(key)
        if solver is None:
            solver = piqp.DenseSolver()
            st = solver.settings
            st.verbose = False
            st.eps_abs = 1e-7
            st.eps_rel = 1e-8
            st.max_iter = 100
            solver.setup(P, q, None, None, G, h_l, h_u)
            self._solvers[key] = solver
        else:
            solver.update(P=P, c=q, G=G, h_l=h_l, h_u=h_u)
        self.piqp_solves += 1
        status = solver.solve()
        if status == piqp.PIQP_SOLVED:
            forces = solver.result.x.reshape(n, 3).copy()
            label = "solved"
        else:
            label = str(status).split(".")[-1]
            if fallback is not None:
                forces = np.asarray(fallback, dtype=float).reshape(n, 3)
            else:
                forces = np.tile(np.asarray(f_d, dtype=float) / n, (n, 1))
        return forces, label
