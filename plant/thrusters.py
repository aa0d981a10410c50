"""Thruster geometry -> effectiveness: Odin's Eq. 10 and the normalisation of Eqs. 11-12.

Any planar layout works: thruster i at (x_i, y_i) in the body frame pushing along angle theta_i gives
the column [cos theta_i, sin theta_i, x_i sin theta_i - y_i cos theta_i] of B (force X, Y, yaw N).

Odin (Sec. 3, Fig. 4): four horizontal thrusters on a circle of radius R_z = 0.4816 m at 45, 135, -135
and -45 deg, each pushing tangentially, i.e. at alpha = 45 deg to the body axes. The first two rows of
this B are Eq. 10's; its yaw row is R_z [1, -1, 1, -1], the sign pattern of Eq. 12. Eq. 10 *prints* the
yaw row as R_z [1, -1, -1, 1], which is minus the surge row divided by sin(alpha): that B has rank 2 and
could not control yaw at all, so the printed row is a typesetting error (see docs/paper-errata.md); Eq. 12
and Tables 1-2 agree with the geometry used here.
"""

from __future__ import annotations

import numpy as np

#: Odin's yaw moment arm R_z [m] and thruster angle alpha [rad], Sec. 3.
ODIN_ARM = 0.4816
ODIN_ALPHA = np.pi / 4
#: Eq. 10's yaw row exactly as printed (for the erratum test).
EQ10_PRINTED_YAW_SIGNS = np.array([1.0, -1.0, -1.0, 1.0])


def planar_thrust_matrix(positions: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """B (3 x m) of thrusters at ``positions`` (m, 2) [m] pushing along ``angles`` (m,) [rad]."""
    xy = np.asarray(positions, dtype=float)
    theta = np.asarray(angles, dtype=float)
    if xy.shape != (theta.size, 2):
        raise ValueError(f"positions must have shape ({theta.size}, 2), got {xy.shape}")
    c, s = np.cos(theta), np.sin(theta)
    return np.vstack([c, s, xy[:, 0] * s - xy[:, 1] * c])


def odin_layout(arm: float = ODIN_ARM) -> tuple[np.ndarray, np.ndarray]:
    """Positions (4, 2) and thrust angles (4,) of 1HT..4HT: at 45, 135, -135, -45 deg, tangential."""
    placement = np.array([ODIN_ALPHA, np.pi - ODIN_ALPHA, ODIN_ALPHA - np.pi, -ODIN_ALPHA])
    positions = arm * np.column_stack([np.cos(placement), np.sin(placement)])
    return positions, placement + np.array([1.0, -1.0, 1.0, -1.0]) * np.pi / 2


def odin_thrust_matrix(arm: float = ODIN_ARM) -> np.ndarray:
    """Eq. 10 (yaw row corrected, see the module docstring): tau = B T, T in newtons."""
    return planar_thrust_matrix(*odin_layout(arm))


def max_generalised_force(thrust_matrix: np.ndarray, max_thrust: float = 1.0) -> np.ndarray:
    """Eq. 11's tau_jm = T_m sum_i |B_ji|: the largest force / moment along each DOF."""
    return max_thrust * np.sum(np.abs(thrust_matrix), axis=1)


def normalise(thrust_matrix: np.ndarray) -> np.ndarray:
    """Eqs. 11-12: B_bar = diag(1 / sum_i |B_ji|) B, so |T_bar_i| <= 1 implies |tau_bar_j| <= 1."""
    b = np.asarray(thrust_matrix, dtype=float)
    return b / np.sum(np.abs(b), axis=1, keepdims=True)


def odin_effectiveness(arm: float = ODIN_ARM) -> np.ndarray:
    """Odin's normalised B_bar of Eq. 12, built from the geometry of Eq. 10."""
    return normalise(odin_thrust_matrix(arm))


def spatial_thrust_matrix(positions: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """B (6 x m) of thrusters at ``positions`` (m, 3) [m] pushing along unit ``directions`` (m, 3).

    Column i is [d_i; r_i x d_i]: force (X, Y, Z) and moment (K, M, N) about the body origin, the
    spatial counterpart of :func:`planar_thrust_matrix`.
    """
    r = np.asarray(positions, dtype=float)
    d = np.asarray(directions, dtype=float)
    if r.ndim != 2 or r.shape[1] != 3 or d.shape != r.shape:
        raise ValueError(f"positions and directions must both have shape (m, 3), got {r.shape} and {d.shape}")
    return np.vstack([d.T, np.cross(r, d).T])
