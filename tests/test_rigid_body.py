"""Fossen's 6-DOF model (plant.rigid_body) against hand-solved steady states and independent oracles.

The oracles: scipy's rotation matrices for R(Theta); Fossen's *other* parametrisations of C_RB (the
linear-velocity-independent one) and C_A (the explicit diagonal-added-mass matrix, SNAME signs); the
vector form of the restoring forces, g = -[f_g + f_b; r_g x f_g + r_b x f_b] with f_g = R^T (0, 0, W)
and f_b = -R^T (0, 0, B). None of them is the code's own formula.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from plant.environment import Water
from plant.integrators import rk4_step
from plant.rigid_body import (
    PitchSingularityError,
    RigidBodyParameters,
    attitude_transform,
    casadi_rhs,
    coriolis_matrix,
    damping_matrix,
    kinematics,
    restoring_force,
    rhs,
    rotation,
)

RNG = np.random.default_rng(11)

#: A test body with every coupling switched on: off-centre CG, CB above it, unequal added masses.
COUPLED = RigidBodyParameters(
    mass=12.0,
    volume=0.0125,
    inertia=(0.3, 0.4, 0.5),
    added_mass=(5.0, 8.0, 15.0, 0.2, 0.15, 0.25),
    linear_damping=(10.0, 12.0, 30.0, 0.3, 0.8, 0.4),
    quadratic_damping=(100.0, 200.0, 180.0, 1.0, 0.5, 1.5),
    r_g=(0.01, -0.02, 0.03),
    r_b=(0.0, 0.01, -0.02),
)


def body(**changes) -> RigidBodyParameters:
    """A symmetric body: CG at the origin, CB 2 cm above; neutrally buoyant unless changed."""
    base = {
        "mass": 13.0,
        "volume": 13.0 / 1000.0,
        "inertia": (0.26, 0.23, 0.37),
        "added_mass": (6.0, 7.0, 18.0, 0.19, 0.14, 0.22),
        "linear_damping": (13.7, 5.0, 33.0, 0.5, 0.8, 0.6),
        "quadratic_damping": (141.0, 217.0, 190.0, 1.19, 0.47, 1.5),
        "r_g": (0.0, 0.0, 0.0),
        "r_b": (0.0, 0.0, -0.02),
        "water_density": 1000.0,
    }
    return RigidBodyParameters(**{**base, **changes})


def simulate(p: RigidBodyParameters, state: np.ndarray, tau: np.ndarray, seconds: float, dt: float = 0.01):
    for _ in range(round(seconds / dt)):
        state = rk4_step(lambda x: rhs(x, tau, p), state, dt)
    return state


def test_a_neutrally_buoyant_body_with_cb_above_cg_left_alone_stays_put():
    p = body()
    assert p.weight == pytest.approx(p.buoyancy, rel=1e-15)
    state = simulate(p, np.zeros(12), np.zeros(6), 5.0)
    np.testing.assert_allclose(state, 0.0, atol=1e-12)


def test_a_released_positively_buoyant_body_rises_at_the_terminal_speed_of_its_damping():
    # heave at rest, level: (m + Z_w') w' = -(d_l w + d_q |w| w) - (B - W)   (z down)
    # terminal w < 0 solves d_q w^2 - d_l w ... i.e. d_q s^2 + d_l s = B - W for the rising speed s = -w
    lift = 5.0
    p = body(volume=(13.0 * 9.81 + lift) / (1000.0 * 9.81))
    d_l, d_q = p.linear_damping[2], p.quadratic_damping[2]
    rising = (-d_l + math.sqrt(d_l**2 + 4.0 * d_q * lift)) / (2.0 * d_q)
    state = simulate(p, np.zeros(12), np.zeros(6), 10.0)
    assert state[8] == pytest.approx(-rising, rel=1e-9)
    np.testing.assert_allclose(state[[0, 1, 3, 4, 5, 6, 7, 9, 10, 11]], 0.0, atol=1e-12)
    assert state[2] < -0.9 * rising * 9.0  # it has risen (z decreases upwards)


def test_a_constant_surge_force_reaches_the_steady_speed_of_the_damping():
    # m_11 u' = X - d_l u - d_q u |u|  ->  u* = (-d_l + sqrt(d_l^2 + 4 d_q X)) / (2 d_q)
    p = body()
    force = 20.0
    d_l, d_q = p.linear_damping[0], p.quadratic_damping[0]
    speed = (-d_l + math.sqrt(d_l**2 + 4.0 * d_q * force)) / (2.0 * d_q)
    state = simulate(p, np.zeros(12), np.array([force, 0, 0, 0, 0, 0]), 10.0)
    assert state[6] == pytest.approx(speed, rel=1e-9)
    np.testing.assert_allclose(state[[1, 2, 3, 4, 5, 7, 8, 9, 10, 11]], 0.0, atol=1e-12)


def test_the_restoring_moment_rights_a_rolled_body():
    p = body()
    state = np.zeros(12)
    state[3] = math.radians(20.0)
    derivative = rhs(state, np.zeros(6), p)
    # K = -(z_g W - z_b B) sin(phi) = -W * 0.02 * sin(phi) (CB 2 cm above CG), over I_x + K_p'
    expected = -p.weight * 0.02 * math.sin(state[3]) / (p.inertia[0] + p.added_mass[3])
    assert derivative[9] == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_coriolis_matrix_is_skew_symmetric_and_does_no_work(seed):
    rng = np.random.default_rng(seed)
    nu = rng.normal(size=6)
    c = coriolis_matrix(nu, COUPLED.mass_matrix)
    np.testing.assert_allclose(c, -c.T, atol=1e-15)
    assert abs(nu @ c @ nu) < 1e-12


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _oracle_rhs(state: np.ndarray, tau: np.ndarray, p: RigidBodyParameters) -> np.ndarray:
    """Fossen's model assembled from other parametrisations (see the module docstring)."""
    phi, theta, psi = state[3:6]
    nu1, nu2 = state[6:9], state[9:]
    m, rg, rb = p.mass, np.array(p.r_g), np.array(p.r_b)
    inertia_o = np.diag(p.inertia) - m * _skew(rg) @ _skew(rg)
    m_rb = np.block([[m * np.eye(3), -m * _skew(rg)], [m * _skew(rg), inertia_o]])
    m_a = np.diag(p.added_mass)
    nu = state[6:]
    c = _oracle_coriolis(nu, p)
    d = np.diag(np.array(p.linear_damping) + np.array(p.quadratic_damping) * np.abs(nu))
    rot = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
    f_g = rot.T @ np.array([0.0, 0.0, p.weight])
    f_b = -rot.T @ np.array([0.0, 0.0, p.buoyancy])
    g = -np.concatenate([f_g + f_b, np.cross(rg, f_g) + np.cross(rb, f_b)])
    nu_dot = np.linalg.solve(m_rb + m_a, tau - c @ nu - d @ nu - g)
    euler_rate = np.array(
        [
            [1, math.sin(phi) * math.tan(theta), math.cos(phi) * math.tan(theta)],
            [0, math.cos(phi), -math.sin(phi)],
            [0, math.sin(phi) / math.cos(theta), math.cos(phi) / math.cos(theta)],
        ]
    )
    return np.concatenate([rot @ nu1, euler_rate @ nu2, nu_dot])


def _oracle_coriolis(nu: np.ndarray, p: RigidBodyParameters) -> np.ndarray:
    """C_RB (linear-velocity-independent parametrisation) + C_A (diagonal added mass, SNAME signs)."""
    nu2 = nu[3:]
    m, rg = p.mass, np.array(p.r_g)
    inertia_o = np.diag(p.inertia) - m * _skew(rg) @ _skew(rg)
    # C_RB, linear-velocity-independent parametrisation
    c_rb = np.block(
        [
            [m * _skew(nu2), -m * _skew(nu2) @ _skew(rg)],
            [m * _skew(rg) @ _skew(nu2), -_skew(inertia_o @ nu2)],
        ]
    )
    # C_A for diagonal added mass, SNAME signs X_udot = -X_u' etc.
    xu, yv, zw, kp, mq, nr = (-a for a in p.added_mass)
    u, v, w, pp, q, r = nu
    c_a = np.array(
        [
            [0, 0, 0, 0, -zw * w, yv * v],
            [0, 0, 0, zw * w, 0, -xu * u],
            [0, 0, 0, -yv * v, xu * u, 0],
            [0, -zw * w, yv * v, 0, -nr * r, mq * q],
            [zw * w, 0, -xu * u, nr * r, 0, -kp * pp],
            [-yv * v, xu * u, 0, -mq * q, kp * pp, 0],
        ]
    )
    return c_rb + c_a


@pytest.mark.parametrize("seed", range(10))
def test_rhs_is_fossens_model_assembled_from_independent_parametrisations(seed):
    rng = np.random.default_rng(100 + seed)
    state = np.concatenate([rng.normal(size=3), rng.uniform(-1.2, 1.2, size=3), rng.normal(size=6)])
    tau = rng.normal(scale=20.0, size=6)
    np.testing.assert_allclose(
        rhs(state, tau, COUPLED), _oracle_rhs(state, tau, COUPLED), rtol=1e-11, atol=1e-11
    )


@pytest.mark.parametrize("seed", range(5))
def test_rotation_is_scipys_zyx_euler_rotation_and_orthogonal(seed):
    phi, theta, psi = np.random.default_rng(seed).uniform(-3.0, 3.0, size=3)
    r = rotation(phi, theta, psi)
    np.testing.assert_allclose(r, Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0, abs=1e-14)
    j = kinematics(np.array([0, 0, 0, phi, 0.4 * theta, psi]))
    np.testing.assert_allclose(j[:3, :3] @ j[:3, :3].T, np.eye(3), atol=1e-14)


def test_euler_rates_reproduce_the_body_angular_velocity():
    # dR/dt = R S(omega): integrate the Euler rates T(Theta) omega for a short time and compare
    phi, theta, psi = 0.3, -0.5, 1.2
    omega = np.array([0.4, -0.2, 0.7])
    h = 1e-6
    rates = attitude_transform(phi, theta) @ omega
    plus = rotation(*(np.array([phi, theta, psi]) + h * rates))
    minus = rotation(*(np.array([phi, theta, psi]) - h * rates))
    derivative = (plus - minus) / (2 * h)
    np.testing.assert_allclose(derivative, rotation(phi, theta, psi) @ _skew(omega), atol=1e-8)


def test_numpy_and_casadi_right_hand_sides_agree():
    f = casadi_rhs(COUPLED)
    for _ in range(20):
        state = np.concatenate([RNG.normal(size=3), RNG.uniform(-1.2, 1.2, size=3), RNG.normal(size=6)])
        tau = RNG.normal(scale=20.0, size=6)
        np.testing.assert_allclose(
            np.asarray(f(state, tau)).ravel(), rhs(state, tau, COUPLED), rtol=1e-12, atol=1e-12
        )


@pytest.mark.parametrize("theta", [math.pi / 2, -math.pi / 2, math.pi / 2 + 1e-8])
def test_the_pitch_singularity_is_refused_with_the_angle_named(theta):
    state = np.zeros(12)
    state[4] = theta
    with pytest.raises(PitchSingularityError, match="pitch theta"):
        rhs(state, np.zeros(6), COUPLED)
    with pytest.raises(ValueError, match="90 deg"):
        kinematics(state[:6])


def test_non_physical_parameters_are_refused():
    with pytest.raises(ValueError, match="mass"):
        body(mass=-1.0)
    with pytest.raises(ValueError, match="added_mass"):
        body(added_mass=(-6.0, 7.0, 18.0, 0.19, 0.14, 0.22))
    with pytest.raises(ValueError, match="r_b"):
        body(r_b=(0.0, 0.0))


def test_parameters_given_as_integer_lists_are_stored_as_tuples_of_floats_so_a_body_is_hashable():
    p = body(
        inertia=[1, 2, 3],
        added_mass=np.array([6, 7, 18, 1, 1, 1]),
        linear_damping=[13, 5, 33, 1, 1, 1],
        quadratic_damping=[141, 217, 190, 1, 0, 1],
        r_g=[0, 0, 0],
        r_b=np.array([0, 0, -1]),
    )
    for name in ("inertia", "added_mass", "linear_damping", "quadratic_damping", "r_g", "r_b"):
        value = getattr(p, name)
        assert isinstance(value, tuple) and all(type(x) is float for x in value), name
    assert p.inertia == (1.0, 2.0, 3.0) and p.r_b == (0.0, 0.0, -1.0)
    assert hash(p) == hash(
        body(
            inertia=(1.0, 2.0, 3.0),
            r_b=(0.0, 0.0, -1.0),
            **{
                "added_mass": (6.0, 7.0, 18.0, 1.0, 1.0, 1.0),
                "linear_damping": (13.0, 5.0, 33.0, 1.0, 1.0, 1.0),
                "quadratic_damping": (141.0, 217.0, 190.0, 1.0, 0.0, 1.0),
            },
        )
    )


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("mass", 0.0, "mass must be positive"),
        ("volume", 0.0, "volume must be positive"),
        ("gravity", 0.0, "gravity must be positive"),
        ("water_density", 0.0, "water_density must be positive"),
        ("inertia", (0.26, 0.23), "inertia must be 3 finite numbers"),
        ("inertia", (0.26, 0.0, 0.37), "inertia must be positive"),
        ("r_g", (0.0, 0.0), "r_g must be 3 finite numbers"),
        ("r_b", (0.0, math.nan, 0.0), "r_b must be 3 finite numbers"),
        ("added_mass", (6.0, 7.0, 18.0, 0.19, 0.14), "added_mass must be 6 finite numbers"),
        ("linear_damping", (13.7, 5.0, math.nan, 0.5, 0.8, 0.6), "linear_damping must be 6 finite numbers"),
        ("linear_damping", (13.7, 5.0, -1.0, 0.5, 0.8, 0.6), "linear_damping must be non-negative"),
        ("quadratic_damping", (141.0, -217.0, 190.0, 1.19, 0.47, 1.5), "quadratic_damping must be non-neg"),
        ("quadratic_damping", (141.0,) * 7, "quadratic_damping must be 6 finite numbers"),
    ],
)
def test_each_non_physical_parameter_is_refused_with_its_name(field, value, message):
    with pytest.raises(ValueError, match=f"RigidBodyParameters.{message}"):
        body(**{field: value})


def test_the_restoring_forces_with_both_centres_off_every_axis_are_the_vector_forms():
    # g = -[f_g + f_b; r_g x f_g + r_b x f_b], f_g = R^T (0, 0, W), f_b = -R^T (0, 0, B) (Fossen 2011 Eq. 4.5)
    p = body(r_g=(0.01, -0.02, 0.03), r_b=(-0.015, 0.01, -0.02), volume=0.0125)
    for phi, theta in ((0.4, -0.3), (-1.0, 0.7), (2.5, 1.2)):
        rot = Rotation.from_euler("ZYX", [0.3, theta, phi]).as_matrix()
        f_g, f_b = rot.T @ np.array([0.0, 0.0, p.weight]), -rot.T @ np.array([0.0, 0.0, p.buoyancy])
        expected = -np.concatenate([f_g + f_b, np.cross(p.r_g, f_g) + np.cross(p.r_b, f_b)])
        np.testing.assert_allclose(
            restoring_force(np.array([0, 0, 0, phi, theta, 0.3]), p), expected, rtol=1e-12, atol=1e-12
        )


@pytest.mark.parametrize("seed", range(3))
def test_the_coriolis_matrix_times_nu_is_fossens_c_rb_plus_c_a(seed):
    # the product C(nu) nu of Theorem 3.2 equals that of the velocity-independent C_RB and the explicit C_A
    nu = np.random.default_rng(200 + seed).normal(size=6)
    np.testing.assert_allclose(
        coriolis_matrix(nu, COUPLED.mass_matrix) @ nu,
        _oracle_coriolis(nu, COUPLED) @ nu,
        rtol=1e-12,
        atol=1e-12,
    )


def test_the_damping_matrix_is_linear_plus_quadratic_in_the_speed_worked_by_hand():
    nu = np.array([0.5, -0.2, 0.1, 1.0, -2.0, 0.0])
    # body(): D_lin (13.7, 5, 33, 0.5, 0.8, 0.6), D_quad (141, 217, 190, 1.19, 0.47, 1.5)
    expected = [13.7 + 70.5, 5.0 + 43.4, 33.0 + 19.0, 0.5 + 1.19, 0.8 + 0.94, 0.6]
    np.testing.assert_allclose(damping_matrix(nu, body()), np.diag(expected), rtol=1e-12, atol=1e-15)


def test_in_water_without_reference_speeds_form_drag_is_referred_to_one_metre_per_second():
    # level, neutral, surging at u in still water: (m + X_u') u' = -(D_l ((1 - f) + f |u| / 1) + D_q |u|) u
    p, f, u = body(), 0.4, 0.5
    state = np.zeros(12)
    state[6] = u
    derivative = rhs(state, np.zeros(6), p, Water(quadratic=f))
    d_l, d_q = p.linear_damping[0], p.quadratic_damping[0]
    expected = -(d_l * ((1.0 - f) + f * u) + d_q * u) * u / (p.mass + p.added_mass[0])
    assert derivative[6] == pytest.approx(expected, rel=1e-12)


def test_the_pitch_singularity_message_names_the_kinematics_and_the_way_out():
    state = np.zeros(12)
    state[4] = math.pi / 2
    with pytest.raises(PitchSingularityError, match=r"ZYX Euler-angle kinematics .* use a quaternion model"):
        rhs(state, np.zeros(6), COUPLED)


def test_the_casadi_function_is_named_and_takes_state_and_tau_by_name():
    f = casadi_rhs(COUPLED)
    assert f.name() == "fossen_6dof"
    assert (f.name_in(), f.name_out()) == (["state", "tau"], ["state_dot"])
    state = np.concatenate([np.zeros(3), [0.1, -0.2, 0.3], np.full(6, 0.2)])
    tau = np.arange(6.0)
    named = np.asarray(f(state=state, tau=tau)["state_dot"]).ravel()
    np.testing.assert_allclose(named, rhs(state, tau, COUPLED), rtol=1e-12, atol=1e-12)
