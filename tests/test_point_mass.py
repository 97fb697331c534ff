"""The point-mass model of the paper's Sec. 2 (Eq. 1) against hand-computed values, on
floats and on pydrake symbolic Expressions."""

import numpy as np
import pytest
from pydrake.symbolic import Expression, MakeVectorContinuousVariable

from drake_locomotion.point_mass import (
    GRAVITY,
    center_of_pressure,
    cop_offset_from_moment,
    grf_eq1,
    heading_frame,
    leg_vector,
    moment_per_mass,
)

G = 9.81  # [m/s²]


def test_gravity_points_down():
    np.testing.assert_allclose(GRAVITY, [0.0, 0.0, -G])


def test_grf_eq1_by_hand():
    # Eq. (1): m c̈ = f + m g  =>  f = m (c̈ - g); g = (0, 0, -9.81).
    m = 40.0
    a = np.array([1.0, -2.0, 3.0])
    np.testing.assert_allclose(grf_eq1(m, a), [40.0, -80.0, 40.0 * (3.0 + G)])
    # Standing still: the ground carries the weight.
    np.testing.assert_allclose(grf_eq1(m, np.zeros(3)), [0.0, 0.0, m * G])
    # Free fall (c̈ = g): no force.
    np.testing.assert_allclose(grf_eq1(m, GRAVITY), np.zeros(3), atol=1e-12)


def test_grf_eq1_is_row_wise():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(7, 3))
    f = grf_eq1(12.5, a)
    assert f.shape == (7, 3)
    for k in range(7):
        # Eq. (1) rearranged per row: m c̈ - f - m g = 0.
        np.testing.assert_allclose(12.5 * a[k] - f[k] - 12.5 * GRAVITY, 0.0, atol=1e-12)


def test_leg_vector_points_from_foothold_to_com():
    np.testing.assert_allclose(leg_vector([0.1, 0.2, 0.54], [0.05, -0.1, 0.02]), [0.05, 0.3, 0.52])


def test_moment_per_mass_by_hand():
    # r = (1, 2, 3), c̈ = 0: s = c̈ - g = (0, 0, 9.81);
    # r × s = (r_y s_z - r_z s_y, r_z s_x - r_x s_z, r_x s_y - r_y s_x) = (2 g, -g, 0).
    np.testing.assert_allclose(moment_per_mass([1.0, 2.0, 3.0], [0.0, 0.0, 0.0]), [2 * G, -G, 0.0])
    # r = (0.1, -0.2, 0.5), c̈ = (1, 2, -1): s = (1, 2, 8.81).
    r = np.array([0.1, -0.2, 0.5])
    s = np.array([1.0, 2.0, -1.0 + G])
    by_hand = np.array(
        [r[1] * s[2] - r[2] * s[1], r[2] * s[0] - r[0] * s[2], r[0] * s[1] - r[1] * s[0]]
    )
    np.testing.assert_allclose(moment_per_mass(r, [1.0, 2.0, -1.0]), by_hand, rtol=1e-12)
    np.testing.assert_allclose(by_hand, np.cross(r, s), rtol=1e-12)


def test_moment_per_mass_is_r_cross_f_over_m():
    rng = np.random.default_rng(1)
    r = rng.normal(size=(5, 3))
    a = rng.normal(size=(5, 3))
    m = 37.0
    np.testing.assert_allclose(
        moment_per_mass(r, a), np.cross(r, grf_eq1(m, a)) / m, rtol=1e-12, atol=1e-12
    )


def test_center_of_pressure_by_hand():
    # CoM 0.54 m above a foothold at the origin, force (10, 0, 400) N:
    # p^p = c - f r_z / f_z = (0.1 - 10·0.54/400, 0.2, 0.54 - 0.54).
    cop = center_of_pressure([0.1, 0.2, 0.54], [0.0, 0.0, 0.0], [10.0, 0.0, 400.0])
    np.testing.assert_allclose(cop, [0.1 - 0.0135, 0.2, 0.0], atol=1e-15)
    # A vertical force puts the CoP right under the CoM.
    cop = center_of_pressure([0.3, -0.1, 0.6], [0.2, 0.0, 0.05], [0.0, 0.0, 392.4])
    np.testing.assert_allclose(cop, [0.3, -0.1, 0.05], atol=1e-15)


@pytest.fixture
def random_contacts():
    rng = np.random.default_rng(2)
    n = 20
    foothold = rng.uniform(-1, 1, size=(n, 3)) * [1.0, 1.0, 0.2]
    com = foothold + rng.uniform([-0.2, -0.2, 0.4], [0.2, 0.2, 0.6], size=(n, 3))
    acceleration = rng.uniform(-3, 3, size=(n, 3))  # c̈_z > g_z: force points up
    return com, foothold, acceleration


def test_center_of_pressure_lies_on_force_line_and_support_plane(random_contacts):
    com, foothold, acceleration = random_contacts
    f = grf_eq1(40.0, acceleration)
    cop = center_of_pressure(com, foothold, f)
    # On the plane z = p^f_z ...
    np.testing.assert_allclose(cop[:, 2], foothold[:, 2], atol=1e-12)
    # ... and on the line through the CoM along f: (p^p - c) × f = 0.
    np.testing.assert_allclose(np.cross(cop - com, f) / 40.0, 0.0, atol=1e-12)
    # Below the CoM, i.e. on the force's side of it.
    assert np.all(cop[:, 2] < com[:, 2])


def test_cop_offset_from_moment_equals_cop_minus_foothold(random_contacts):
    com, foothold, acceleration = random_contacts
    mu = moment_per_mass(com - foothold, acceleration)
    s_z = acceleration[:, 2] - GRAVITY[2]
    offset = cop_offset_from_moment(mu, s_z)
    cop = center_of_pressure(com, foothold, grf_eq1(40.0, acceleration))
    np.testing.assert_allclose(offset, (cop - foothold)[:, :2], rtol=1e-10, atol=1e-12)
    # One row at a time (no leading axis) gives the same.
    np.testing.assert_allclose(
        cop_offset_from_moment(mu[3], s_z[3]), (cop - foothold)[3, :2], rtol=1e-10, atol=1e-12
    )


def test_heading_frame():
    psi = 0.7
    forward, left = heading_frame(psi)
    np.testing.assert_allclose(forward, [np.cos(psi), np.sin(psi)])
    np.testing.assert_allclose(left, [-np.sin(psi), np.cos(psi)])
    # Left is forward turned by +90° (counter-clockwise).
    np.testing.assert_allclose(forward[0] * left[1] - forward[1] * left[0], 1.0)
    np.testing.assert_allclose(forward @ left, 0.0, atol=1e-15)


def _evaluate(expressions, env) -> np.ndarray:
    def one(e):
        return (e if isinstance(e, Expression) else Expression(e)).Evaluate(env)

    return np.vectorize(one, otypes=[float])(expressions)


def _symbols(n: int | None = None):
    """Symbolic c, p, c̈ (shape (3,) or (n, 3)), numeric values for them, and the
    Environment (a mapping Variable -> value) that binds them."""
    rng = np.random.default_rng(3)
    shape = (3,) if n is None else (n, 3)
    size = int(np.prod(shape))
    symbols = {
        name: MakeVectorContinuousVariable(size, name).reshape(shape) for name in ("c", "p", "a")
    }
    values = {
        "p": rng.uniform(-0.1, 0.1, size=shape),
        "a": rng.uniform(-2.0, 2.0, size=shape),
    }
    values["c"] = values["p"] + rng.uniform([-0.1, -0.1, 0.45], [0.1, 0.1, 0.6], size=shape)
    env = {
        v: x
        for name in symbols
        for v, x in zip(symbols[name].ravel(), values[name].ravel(), strict=True)
    }
    return symbols, values, env


# numpy flags spurious floating-point errors after object-dtype loops over Expressions.
symbolic = pytest.mark.filterwarnings("ignore::RuntimeWarning")


@symbolic
@pytest.mark.parametrize("n", [None, 4], ids=["one_point", "batch"])
def test_eq1_moment_and_offset_on_symbolic_arrays(n):
    sym, val, env = _symbols(n)
    c, p, a = sym["c"], sym["p"], sym["a"]
    cv, pv, av = val["c"], val["p"], val["a"]
    m = 40.0

    f_sym = grf_eq1(m, a)
    r_sym = leg_vector(c, p)
    mu_sym = moment_per_mass(r_sym, a)
    offset_sym = cop_offset_from_moment(mu_sym, a[..., 2] - GRAVITY[2])
    for arr in (f_sym, r_sym, mu_sym, offset_sym):
        assert arr.dtype == object

    np.testing.assert_allclose(_evaluate(f_sym, env), m * (av - GRAVITY), rtol=1e-14)
    np.testing.assert_allclose(_evaluate(r_sym, env), cv - pv, rtol=1e-14)
    np.testing.assert_allclose(
        _evaluate(mu_sym, env), np.cross(cv - pv, av - GRAVITY), rtol=1e-12, atol=1e-14
    )
    cop = center_of_pressure(cv, pv, grf_eq1(m, av))
    np.testing.assert_allclose(_evaluate(offset_sym, env), (cop - pv)[..., :2], rtol=1e-10)


@symbolic
def test_center_of_pressure_on_symbolic_batch():
    sym, val, env = _symbols(4)
    cop_sym = center_of_pressure(sym["c"], sym["p"], grf_eq1(40.0, sym["a"]))
    expected = center_of_pressure(val["c"], val["p"], grf_eq1(40.0, val["a"]))
    np.testing.assert_allclose(_evaluate(cop_sym, env), expected, rtol=1e-12)


@symbolic
def test_center_of_pressure_on_one_symbolic_point():
    # The module promises every function on Expression arrays; a single point (shape
    # (3,)) is the common case (one knot of a program).
    sym, val, env = _symbols(None)
    cop_sym = center_of_pressure(sym["c"], sym["p"], grf_eq1(40.0, sym["a"]))
    expected = center_of_pressure(val["c"], val["p"], grf_eq1(40.0, val["a"]))
    np.testing.assert_allclose(_evaluate(cop_sym, env), expected, rtol=1e-12)


def test_functions_on_autodiff_arrays():
    from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff

    r0 = np.array([0.1, -0.2, 0.5])
    a0 = np.array([1.0, 2.0, -1.0])
    r = InitializeAutoDiff(r0).ravel()
    mu = moment_per_mass(r, a0)
    np.testing.assert_allclose(ExtractValue(mu).ravel(), np.cross(r0, a0 - GRAVITY), rtol=1e-12)
    # d(r × s)/dr = -[s]×, the skew matrix of s.
    s = a0 - GRAVITY
    skew = np.array([[0, -s[2], s[1]], [s[2], 0, -s[0]], [-s[1], s[0], 0]])
    np.testing.assert_allclose(ExtractGradient(mu), -skew, rtol=1e-12, atol=1e-15)
