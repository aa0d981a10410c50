"""The virtual velocity laws: backstepping (Eq. 2) and its filtered form (Eq. 4), with their time derivative.

Both are one formula with an "error term" E: E = e (the tracking error, Eq. 2) or E = V (the shunting
filter's output, Eq. 4):

    u_c = k (E_x cos psi + E_y sin psi) + (u_d cos e_psi - v_d sin e_psi)
    v_c = k (-E_x sin psi + E_y cos psi) + (u_d sin e_psi + v_d cos e_psi)
    r_c = r_d + k_psi E_psi

The feed-forward part is R(e_psi) (u_d, v_d), the desired velocity seen from the vehicle's frame, so with
q = q_c and E = e the position errors obey e' = -k e and the heading error e_psi' = -k_psi e_psi.

The dynamic controller needs q_c'. It is differentiated analytically here, by the chain rule, from
quantities the loop knows without differentiating a measurement: psi' = r, e_psi' = r_d - r, u_d', v_d'
from the trajectory, and E' = e' = eta_d' - J(psi) q (Eq. 2) or E' = V' from Eq. 3 itself (Eq. 4).
"""

from __future__ import annotations

import math

import numpy as np


def velocity_command(
    error: np.ndarray, psi: float, e_psi: float, q_d: np.ndarray, k: float, k_psi: float
) -> np.ndarray:
    """q_c of Eq. 2 (``error`` = e) or Eq. 4 (``error`` = V); ``e_psi`` is the heading error psi_d - psi."""
    ex, ey, epsi = error.tolist()
    u_d, v_d, r_d = q_d.tolist()
    c, s = math.cos(psi), math.sin(psi)
    ce, se = math.cos(e_psi), math.sin(e_psi)
    return np.array(
        [
            k * (ex * c + ey * s) + (u_d * ce - v_d * se),
            k * (-ex * s + ey * c) + (u_d * se + v_d * ce),
            r_d + k_psi * epsi,
        ]
    )


def velocity_command_rate(
    error: np.ndarray,
    error_rate: np.ndarray,
    psi: float,
    r: float,
    e_psi: float,
    q_d: np.ndarray,
    q_d_dot: np.ndarray,
    k: float,
    k_psi: float,
) -> np.ndarray:
    """dq_c/dt of :func:`velocity_command` by the chain rule, with psi' = r and e_psi' = r_d - r."""
    ex, ey, _ = error.tolist()
    dex, dey, depsi = error_rate.tolist()
    u_d, v_d, r_d = q_d.tolist()
    du_d, dv_d, dr_d = q_d_dot.tolist()
    c, s = math.cos(psi), math.sin(psi)
    ce, se = math.cos(e_psi), math.sin(e_psi)
    e_psi_rate = r_d - r
    return np.array(
        [
            k * (dex * c + dey * s + r * (-ex * s + ey * c))
            + (du_d * ce - dv_d * se)
            - e_psi_rate * (u_d * se + v_d * ce),
            k * (-dex * s + dey * c - r * (ex * c + ey * s))
            + (du_d * se + dv_d * ce)
            + e_psi_rate * (u_d * ce - v_d * se),
            dr_d + k_psi * depsi,
        ]
    )
