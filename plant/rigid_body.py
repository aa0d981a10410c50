"""Fossen's 6-DOF rigid body in water: M nu' + C(nu) nu + D(nu) nu + g(eta) = tau, eta' = J(eta) nu.

Notation and equations from T. I. Fossen, *Handbook of Marine Craft Hydrodynamics and Motion Control*,
Wiley 2011 (cited below as "Fossen 2011"). Frames: body x forward, y starboard, z down, about the body
origin CO; the inertial frame is north-east-down. State (12,): eta = (x, y, z, phi, theta, psi), ZYX
Euler angles (roll, pitch, yaw), then nu = (u, v, w, p, q, r) in the body frame.

* M = M_RB + M_A. M_RB = [[m I, -m S(r_g)], [m S(r_g), I_o]] with I_o = I_g - m S(r_g)^2 the inertia
  about CO (Fossen 2011, Sec. 3.3, the rigid-body system inertia matrix and the parallel-axis theorem).
  M_A = diag(X_u', Y_v', Z_w', K_p', M_q', N_r') with the added-mass *magnitudes* (positive: the sign
  convention X_u' = -X_{u dot}).
* C = C_RB + C_A. For any symmetric M = [[M11, M12], [M21, M22]] Fossen 2011 Theorem 3.2 gives the
  skew-symmetric C(nu) = [[0, -S(a)], [-S(a), -S(b)]], a = M11 nu_1 + M12 nu_2, b = M21 nu_1 + M22 nu_2;
  C_RB is it for M_RB and C_A (Sec. 6.3) for M_A. C is linear in M, so C_RB + C_A = C(M) for the total M,
  and C(nu) nu = [nu_2 x a; nu_1 x a + nu_2 x b] is how :func:`fossen_6dof` evaluates it.
* D(nu) = D_lin + diag(D_quad) |nu| (diagonal linear plus quadratic damping, positive coefficients).
* g(eta), Fossen 2011 Eq. 4.6, with W = m g and B = rho g V:

      g = [ (W - B) s_theta,  -(W - B) c_theta s_phi,  -(W - B) c_theta c_phi,
            -(y_g W - y_b B) c_theta c_phi + (z_g W - z_b B) c_theta s_phi,
             (z_g W - z_b B) s_theta + (x_g W - x_b B) c_theta c_phi,
            -(x_g W - x_b B) c_theta s_phi - (y_g W - y_b B) s_theta ].

* J(eta) = diag(R(Theta), T(Theta)): R = R_z(psi) R_y(theta) R_x(phi) (Fossen 2011 Eq. 2.18) and
  T = [[1, s_phi t_theta, c_phi t_theta], [0, c_phi, -s_phi], [0, s_phi / c_theta, c_phi / c_theta]]
  (Eq. 2.28). T is singular at theta = +-90 deg: :func:`rhs` raises :class:`PitchSingularityError` when
  |cos theta| < 1e-6. The CasADi function cannot raise; it returns inf/nan there.

The equations are written once, in :func:`fossen_6dof`, over any scalar type with ``cos``, ``sin`` and
``fabs`` (Python floats for :func:`rhs`, CasADi SX for :func:`casadi_rhs`), like ``plant.dynamics.eq1``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cache, cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from plant.optional import casadi

if TYPE_CHECKING:
    from plant.environment import Water

if TYPE_CHECKING:
    import casadi as ca

#: |cos theta| below which the Euler-angle kinematics are refused (theta within ~1e-6 rad of +-90 deg).
PITCH_SINGULARITY_TOLERANCE = 1e-6


class PitchSingularityError(ValueError):
    """The ZYX Euler-angle kinematics T(Theta) are singular: pitch theta is at +-90 deg."""


def skew(v: Sequence[float]) -> np.ndarray:
    """S(v) with S(v) w = v x w (Fossen 2011 Eq. 2.10)."""
    x, y, z = (float(c) for c in v)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _triple(values: Any, name: str) -> tuple[float, float, float]:
    array = np.asarray(values, dtype=float)
    if array.shape != (3,) or not np.all(np.isfinite(array)):
        raise ValueError(f"RigidBodyParameters.{name} must be 3 finite numbers, got {values!r}")
    x, y, z = array.tolist()
    return x, y, z


def _six(values: Any, name: str) -> tuple[float, ...]:
    array = np.asarray(values, dtype=float)
    if array.shape != (6,) or not np.all(np.isfinite(array)):
        raise ValueError(f"RigidBodyParameters.{name} must be 6 finite numbers, got {values!r}")
    if np.any(array < 0.0):
        raise ValueError(f"RigidBodyParameters.{name} must be non-negative (magnitudes), got {values!r}")
    return tuple(array.tolist())


@dataclass(frozen=True)
class RigidBodyParameters:
    """Mass, hydrostatics and hydrodynamics of a 6-DOF vehicle (Fossen 2011 notation, SI units).

    Parameters
    ----------
    mass : float
        m [kg], dry mass in air (W = m g).
    volume : float
        Displaced volume V [m^3]; B = rho g V.
    inertia : tuple of 3 float
        (I_x, I_y, I_z) [kg m^2], principal moments about the centre of gravity (products taken zero).
    added_mass : tuple of 6 float
        Magnitudes (X_u', Y_v', Z_w', K_p', M_q', N_r') [kg, kg m^2] of the diagonal M_A.
    linear_damping : tuple of 6 float
        Magnitudes (X_u, Y_v, Z_w, K_p, M_q, N_r) of D_lin [N s/m, N m s/rad].
    quadratic_damping : tuple of 6 float
        Magnitudes (X_u|u|, ..., N_r|r|) of the quadratic damping [N s^2/m^2, N m s^2/rad^2].
    r_g, r_b : tuple of 3 float
        Centres of gravity and buoyancy [m] in the body frame (z down).
    gravity : float
        g [m/s^2]; default 9.81, a choice (a vehicle's module sets its source's value).
    water_density : float
        rho [kg/m^3]; default 1000 (fresh water), a choice likewise.
    """

    mass: float
    volume: float
    inertia: tuple[float, float, float]
    added_mass: tuple[float, ...]
    linear_damping: tuple[float, ...]
    quadratic_damping: tuple[float, ...]
    r_g: tuple[float, float, float] = (0.0, 0.0, 0.0)
    r_b: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gravity: float = 9.81
    water_density: float = 1000.0
    description: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        for name in ("mass", "volume", "gravity", "water_density"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"RigidBodyParameters.{name} must be positive, got {value!r}")
        inertia = _triple(self.inertia, "inertia")
        if min(inertia) <= 0.0:
            raise ValueError(f"RigidBodyParameters.inertia must be positive, got {self.inertia!r}")
        object.__setattr__(self, "inertia", inertia)
        object.__setattr__(self, "r_g", _triple(self.r_g, "r_g"))
        object.__setattr__(self, "r_b", _triple(self.r_b, "r_b"))
        object.__setattr__(self, "added_mass", _six(self.added_mass, "added_mass"))
        object.__setattr__(self, "linear_damping", _six(self.linear_damping, "linear_damping"))
        object.__setattr__(self, "quadratic_damping", _six(self.quadratic_damping, "quadratic_damping"))

    @property
    def weight(self) -> float:
        """W = m g [N]."""
        return self.mass * self.gravity

    @property
    def buoyancy(self) -> float:
        """B = rho g V [N]."""
        return self.water_density * self.gravity * self.volume

    @cached_property
    def rigid_body_mass(self) -> np.ndarray:
        """M_RB (6 x 6) about CO (Fossen 2011 Sec. 3.3), with I_o = I_g - m S(r_g)^2."""
        m, s = self.mass, skew(self.r_g)
        inertia_o = np.diag(self.inertia) - m * s @ s
        return np.block([[m * np.eye(3), -m * s], [m * s, inertia_o]])

    @cached_property
    def mass_matrix(self) -> np.ndarray:
        """M = M_RB + M_A."""
        return self.rigid_body_mass + np.diag(self.added_mass)

    @cached_property
    def inverse_mass(self) -> np.ndarray:
        """M^-1, computed once."""
        return np.linalg.inv(self.mass_matrix)

    @cached_property
    def sparse_rows(self) -> tuple[tuple[tuple[tuple[int, float], ...], ...], ...]:
        """The nonzero (column, value) pairs of each row of M and of M^-1, as Python floats, computed once:
        what :func:`fossen_6dof` multiplies by, so a call does no array conversion."""
        return tuple(
            tuple(tuple((j, float(v)) for j, v in enumerate(row) if v != 0.0) for row in matrix)
            for matrix in (self.mass_matrix, self.inverse_mass)
        )

    @cached_property
    def rigid_body_rows(self) -> tuple[tuple[tuple[int, float], ...], ...]:
        """The nonzero (column, value) pairs of each row of M_RB (the current needs it apart from M_A)."""
        return tuple(
            tuple((j, float(v)) for j, v in enumerate(row) if v != 0.0) for row in self.rigid_body_mass
        )


def restoring(phi: Any, theta: Any, p: RigidBodyParameters, cos: Callable, sin: Callable) -> list[Any]:
    """g(eta) of Fossen 2011 Eq. 4.6 over any scalar type (it depends on roll and pitch only)."""
    cphi, sphi, cth, sth = cos(phi), sin(phi), cos(theta), sin(theta)
    w, bu = p.weight, p.buoyancy
    xg, yg, zg = p.r_g
    xb, yb, zb = p.r_b
    return [
        (w - bu) * sth,
        -(w - bu) * cth * sphi,
        -(w - bu) * cth * cphi,
        -(yg * w - yb * bu) * cth * cphi + (zg * w - zb * bu) * cth * sphi,
        (zg * w - zb * bu) * sth + (xg * w - xb * bu) * cth * cphi,
        -(xg * w - xb * bu) * cth * sphi - (yg * w - yb * bu) * sth,
    ]


def _cross(x: Sequence[Any], y: Sequence[Any]) -> list[Any]:
    return [x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]]


def _coriolis(nu: Sequence[Any], momentum: Sequence[Any]) -> list[Any]:
    """C(nu) nu = [nu2 x a; nu1 x a + nu2 x b] for (a; b) = M nu (Fossen 2011 Theorem 3.2)."""
    a, b, v1, v2 = momentum[:3], momentum[3:], nu[:3], nu[3:]
    bottom = [s + t for s, t in zip(_cross(v1, a), _cross(v2, b), strict=True)]
    return [*_cross(v2, a), *bottom]


def _times(rows: tuple[tuple[tuple[int, float], ...], ...], x: Sequence[Any]) -> list[Any]:
    return [sum(value * x[j] for j, value in row) for row in rows]


def fossen_6dof(
    state: Sequence[Any],
    tau: Sequence[Any],
    p: RigidBodyParameters,
    cos: Callable,
    sin: Callable,
    fabs: Callable,
    water: Water | None = None,
    reference_speed: Sequence[float] | None = None,
) -> tuple[Any, ...]:
    """(eta', nu') for ``state`` = (eta, nu) (12 scalars) and ``tau`` (6 scalars, N and N m).

    Written over any scalar type (see the module docstring); it does not check the pitch singularity.
    In still water (``water`` None) the kinetics are M nu' + C(nu) nu + D(nu) nu + g = tau. In
    ``water`` (``plant.environment``) they are Fossen's (2011, Sec. 10.3) equations of relative motion
    with nu_r = nu - nu_c, nu_c = (R^T V_c, 0) the current in the body frame:

        M_RB nu' + C_RB(nu) nu + M_A nu_r' + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau + tau_ext,

    nu_r' = nu' - nu_c', nu_c' = (-omega x R^T V_c, 0) for a current constant in the inertial frame,
    tau_ext = (R^T F, R^T (0, 0, N)) the external force and yaw moment fixed in the inertial frame,
    and the linear damping of each DOF turned into form drag by the share f = ``water.quadratic``,
    D_lin,i ((1 - f) + f |nu_r,i| / U_i) + D_quad,i |nu_r,i|, U = ``reference_speed``.
    """
    _, _, _, phi, theta, psi = state[:6]
    nu = state[6:]
    cphi, sphi, cth, sth, cpsi, spsi = cos(phi), sin(phi), cos(theta), sin(theta), cos(psi), sin(psi)
    mass, inverse = p.sparse_rows
    rotation_rows = (  # R(Theta), Fossen 2011 Eq. 2.18
        (cpsi * cth, -spsi * cphi + cpsi * sth * sphi, spsi * sphi + cpsi * cphi * sth),
        (spsi * cth, cpsi * cphi + sphi * sth * spsi, -cpsi * sphi + sth * spsi * cphi),
        (-sth, cth * sphi, cth * cphi),
    )
    restoring_ = restoring(phi, theta, p, cos, sin)
    if water is None:
        coriolis = _coriolis(nu, _times(mass, nu))
        damping = [(p.linear_damping[i] + p.quadratic_damping[i] * fabs(nu[i])) * nu[i] for i in range(6)]
        net = [tau[i] - coriolis[i] - damping[i] - restoring_[i] for i in range(6)]
    else:
        net = _relative_net(nu, tau, p, water, rotation_rows, restoring_, fabs, reference_speed)
    nu_dot = _times(inverse, net)
    u, v, w_, pr, q, r = nu
    position_rate = [row[0] * u + row[1] * v + row[2] * w_ for row in rotation_rows]
    attitude_rate = [  # T(Theta) nu_2, Fossen 2011 Eq. 2.28
        pr + (sphi * q + cphi * r) * sth / cth,
        cphi * q - sphi * r,
        (sphi * q + cphi * r) / cth,
    ]
    return (*position_rate, *attitude_rate, *nu_dot)


def _relative_net(
    nu: Sequence[Any],
    tau: Sequence[Any],
    p: RigidBodyParameters,
    water: Water,
    rotation_rows: tuple[tuple[Any, ...], ...],
    restoring_: list[Any],
    fabs: Callable,
    reference_speed: Sequence[float] | None,
) -> list[Any]:
    """M nu' of :func:`fossen_6dof` in ``water``: tau + tau_ext - C_RB(nu) nu - C_A(nu_r) nu_r - D - g
    + M_A nu_c'."""
    current = [*water.current, 0.0][:3]
    body_current = [sum(rotation_rows[i][j] * current[i] for i in range(3)) for j in range(3)]  # R^T V_c
    nu_r = [nu[i] - body_current[i] for i in range(3)] + list(nu[3:])
    added = p.added_mass
    rigid = p.rigid_body_rows
    coriolis = [
        s + t
        for s, t in zip(
            _coriolis(nu, _times(rigid, nu)),
            _coriolis(nu_r, [added[i] * nu_r[i] for i in range(6)]),
            strict=True,
        )
    ]
    f = water.quadratic
    speeds = reference_speed if reference_speed is not None else (1.0,) * 6
    damping = [
        (
            p.linear_damping[i] * ((1.0 - f) + f * fabs(nu_r[i]) / speeds[i])
            + p.quadratic_damping[i] * fabs(nu_r[i])
        )
        * nu_r[i]
        for i in range(6)
    ]
    current_rate = [-c for c in _cross(nu[3:], body_current)]  # nu_c' = -omega x nu_c (linear part)
    fx, fy, fn = water.external_force
    force = [rotation_rows[0][j] * fx + rotation_rows[1][j] * fy for j in range(3)]
    moment = [rotation_rows[2][j] * fn for j in range(3)]
    external = [*force, *moment]
    return [
        tau[i]
        + external[i]
        - coriolis[i]
        - damping[i]
        - restoring_[i]
        + (added[i] * current_rate[i] if i < 3 else 0.0)
        for i in range(6)
    ]


def check_pitch(theta: float) -> None:
    """Raise :class:`PitchSingularityError` if |cos theta| < 1e-6 (theta at +-90 deg)."""
    if abs(math.cos(theta)) < PITCH_SINGULARITY_TOLERANCE:
        raise PitchSingularityError(
            f"pitch theta = {math.degrees(theta):.6f} deg is at the +-90 deg singularity of the ZYX "
            "Euler-angle kinematics (|cos theta| < 1e-6); use a quaternion model for such attitudes"
        )


def rhs(
    state: np.ndarray,
    tau: np.ndarray,
    p: RigidBodyParameters,
    water: Water | None = None,
    reference_speed: Sequence[float] | None = None,
) -> np.ndarray:
    """d(state)/dt (12,) for one state (12,) and generalised force tau (6,) in N, N m (``water``: see
    :func:`fossen_6dof`).

    Raises
    ------
    PitchSingularityError
        If the pitch angle is within about 1e-6 rad of +-90 deg.
    """
    values = np.asarray(state, dtype=float).tolist()
    check_pitch(values[4])
    forces = np.asarray(tau, dtype=float).tolist()
    return np.array(fossen_6dof(values, forces, p, math.cos, math.sin, abs, water, reference_speed))


def casadi_rhs(p: RigidBodyParameters) -> ca.Function:
    """The same right-hand side as a CasADi SX Function ``f(state, tau) -> state'`` (no singularity guard)."""
    ca = casadi()
    state = ca.SX.sym("state", 12)
    tau = ca.SX.sym("tau", 6)
    derivative = ca.vertcat(*fossen_6dof(ca.vertsplit(state), ca.vertsplit(tau), p, ca.cos, ca.sin, ca.fabs))
    return ca.Function("fossen_6dof", [state, tau], [derivative], ["state", "tau"], ["state_dot"])


def rotation(phi: float, theta: float, psi: float) -> np.ndarray:
    """R(Theta) = R_z(psi) R_y(theta) R_x(phi), body -> inertial (Fossen 2011 Eq. 2.18)."""
    cphi, sphi, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cpsi, spsi = math.cos(psi), math.sin(psi)
    rz = np.array([[cpsi, -spsi, 0.0], [spsi, cpsi, 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[cth, 0.0, sth], [0.0, 1.0, 0.0], [-sth, 0.0, cth]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cphi, -sphi], [0.0, sphi, cphi]])
    return rz @ ry @ rx


def attitude_transform(phi: float, theta: float) -> np.ndarray:
    """T(Theta): body rates (p, q, r) -> Euler-angle rates (Fossen 2011 Eq. 2.28); refused at +-90 deg."""
    check_pitch(theta)
    cphi, sphi, cth, tth = math.cos(phi), math.sin(phi), math.cos(theta), math.tan(theta)
    return np.array([[1.0, sphi * tth, cphi * tth], [0.0, cphi, -sphi], [0.0, sphi / cth, cphi / cth]])


def kinematics(eta: np.ndarray) -> np.ndarray:
    """J(eta) = diag(R(Theta), T(Theta)) (6 x 6)."""
    phi, theta, psi = (float(a) for a in eta[3:6])
    j = np.zeros((6, 6))
    j[:3, :3] = rotation(phi, theta, psi)
    j[3:, 3:] = attitude_transform(phi, theta)
    return j


def coriolis_matrix(nu: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """C(nu) of Fossen 2011 Theorem 3.2 for a symmetric M (6 x 6): skew-symmetric, so nu^T C nu = 0."""
    nu = np.asarray(nu, dtype=float)
    a = mass[:3, :3] @ nu[:3] + mass[:3, 3:] @ nu[3:]
    b = mass[3:, :3] @ nu[:3] + mass[3:, 3:] @ nu[3:]
    c = np.zeros((6, 6))
    c[:3, 3:] = -skew(a)
    c[3:, :3] = -skew(a)
    c[3:, 3:] = -skew(b)
    return c


def damping_matrix(nu: np.ndarray, p: RigidBodyParameters) -> np.ndarray:
    """D(nu) = D_lin + diag(D_quad) |nu|."""
    return np.diag(np.asarray(p.linear_damping) + np.asarray(p.quadratic_damping) * np.abs(nu))


def restoring_force(eta: np.ndarray, p: RigidBodyParameters) -> np.ndarray:
    """g(eta) of Fossen 2011 Eq. 4.6 (6,), as a numpy vector."""
    return np.array(restoring(float(eta[3]), float(eta[4]), p, math.cos, math.sin))


def inverse_attitude_transform(phi: float, theta: float) -> np.ndarray:
    """T(Theta)^-1: Euler-angle rates -> body rates (Fossen 2011 Eq. 2.28 inverted); defined everywhere."""
    cphi, sphi, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    return np.array([[1.0, 0.0, -sth], [0.0, cphi, cth * sphi], [0.0, -sphi, cphi * cth]])


def inverse_kinematics(eta: np.ndarray) -> np.ndarray:
    """J(eta)^-1 = diag(R^T, T^-1) (6 x 6): inertial rates of eta -> body velocity nu. No singularity."""
    phi, theta, psi = (float(a) for a in eta[3:6])
    j = np.zeros((6, 6))
    j[:3, :3] = rotation(phi, theta, psi).T
    j[3:, 3:] = inverse_attitude_transform(phi, theta)
    return j


def inverse_kinematics_rate(eta: np.ndarray, eta_dot: np.ndarray) -> np.ndarray:
    """d/dt J(eta)^-1 along eta' (6 x 6): R^T' = -S(omega) R^T, omega = T^-1 Theta'; T^-1'."""
    phi, theta, psi = (float(a) for a in eta[3:6])
    dphi, dtheta = float(eta_dot[3]), float(eta_dot[4])
    cphi, sphi, cth, sth = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    t_inv = inverse_attitude_transform(phi, theta)
    omega = t_inv @ np.asarray(eta_dot[3:6], dtype=float)
    j = np.zeros((6, 6))
    j[:3, :3] = -skew(omega) @ rotation(phi, theta, psi).T
    j[3:, 3:] = np.array(
        [
            [0.0, 0.0, -cth * dtheta],
            [0.0, -sphi * dphi, -sth * sphi * dtheta + cth * cphi * dphi],
            [0.0, -cphi * dphi, -sphi * cth * dphi - cphi * sth * dtheta],
        ]
    )
    return j


@cache
def casadi_jacobian(p: RigidBodyParameters) -> ca.Function | None:
    """d rhs / d state of :func:`casadi_rhs` by CasADi's exact differentiation, ``f(state, tau) -> (12, 12)``,
    built once per parameter set; None without the optional ``casadi`` extra."""
    try:
        ca = casadi()
    except ImportError:
        return None
    function = casadi_rhs(p)
    state, tau = ca.SX.sym("state", 12), ca.SX.sym("tau", 6)
    return ca.Function("fossen_jacobian", [state, tau], [ca.jacobian(function(state, tau), state)])
