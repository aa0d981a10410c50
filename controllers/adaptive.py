"""The adaptive baseline of Sec. 5.3.1: Slotine & Li's adaptive controller in Fossen's earth-fixed form.

    tau = Phi(q_r', q_r, q, eta) theta_hat - J^T(eta) K_d s                          (Eq. 24)
    theta_hat' = -Gamma Phi^T J^-1(eta) s                                            (Eq. 25)

with, as in Fossen & Sagatun (1991) and Fossen's *Guidance and Control of Ocean Vehicles* (1994), which
Eqs. 24-25 transcribe: eta_tilde = eta - eta_d (heading error wrapped),
s = eta_tilde' + Lambda eta_tilde, the reference eta_r' = eta_d' - Lambda eta_tilde,
q_r = J^-1 eta_r', and Phi theta = M q_r' + C(q) q_r + D q_r linear in the parameters
theta = (m_xy, m_psi, d_u, d_v, d_r) of Eq. 1:

    Phi = [[u_r' - v r_r,     0,     u_r, 0,   0  ],
           [v_r' + u r_r,     0,     0,   v_r, 0  ],
           [v u_r - u v_r,    r_r',  0,   0,   r_r]].

The Lyapunov function 1/2 s^T M_eta s + 1/2 theta_tilde^T Gamma^-1 theta_tilde then decreases as
-s^T (D_eta + K_d) s, C being skew-symmetric.

What the paper leaves open, and our choice: Lambda (we take 2, the outer-loop gain k of Eq. 2, so both
methods ask the same position-error bandwidth) and theta_hat(0) (we take the model the cascaded
controller's M_hat, D_hat use, ``model``: both start from the same knowledge). K_d = 20 and Gamma = 1
are the paper's, applied as K_d I and Gamma I in SI units.
"""

from __future__ import annotations

import math

import numpy as np

from controllers.base import Command, Controller, Reference, posture_error
from plant.dynamics import rotation
from plant.parameters import ODIN, OdinParameters


def parameter_vector(model: OdinParameters) -> np.ndarray:
    """theta = (m_xy, m_psi, d_u, d_v, d_r), the parameters Eq. 1 is linear in."""
    return np.array([model.m_xy, model.m_psi, model.d_u, model.d_v, model.d_r])


def regressor(q_r_dot: np.ndarray, q_r: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Phi (3 x 5) with Phi theta = M q_r' + C(q) q_r + D q_r (see the module docstring)."""
    du, dv, dr = q_r_dot.tolist()
    ur, vr, rr = q_r.tolist()
    u, v, _ = q.tolist()
    return np.array(
        [
            [du - v * rr, 0.0, ur, 0.0, 0.0],
            [dv + u * rr, 0.0, 0.0, vr, 0.0],
            [v * ur - u * vr, dr, 0.0, 0.0, rr],
        ]
    )


class AdaptiveSlotineLi(Controller):
    """``adaptive``: Eqs. 24-25; state theta_hat, reset to ``model``'s parameters."""

    name = "adaptive"

    def __init__(
        self, model: OdinParameters = ODIN, *, k_d: float = 20.0, gamma: float = 1.0, lam: float = 2.0
    ) -> None:
        if not (k_d >= 0.0 and gamma >= 0.0 and lam > 0.0):
            raise ValueError(f"need K_d >= 0, Gamma >= 0, Lambda > 0; got {k_d}, {gamma}, {lam}")
        self.model = model
        self.k_d, self.gamma, self.lam = float(k_d), float(gamma), float(lam)
        super().__init__()

    def reset(self) -> None:
        self.theta = parameter_vector(self.model)
        self._before = self.theta

    def hold(self) -> None:
        self.theta = self._before

    def command(self, eta: np.ndarray, q: np.ndarray, reference: Reference, dt: float) -> Command:
        psi, r = float(eta[2]), float(q[2])
        j = rotation(psi)
        error = -posture_error(reference.eta, eta)  # eta_tilde = eta - eta_d
        error_rate = j @ q - reference.eta_dot
        s = error_rate + self.lam * error
        eta_r_dot = reference.eta_dot - self.lam * error
        eta_r_ddot = reference.eta_ddot - self.lam * error_rate
        c, sn = math.cos(psi), math.sin(psi)
        d_jt = np.array([[-sn, c, 0.0], [-c, -sn, 0.0], [0.0, 0.0, 0.0]])  # dJ^T / dpsi
        q_r = j.T @ eta_r_dot
        q_r_dot = j.T @ eta_r_ddot + r * (d_jt @ eta_r_dot)
        phi = regressor(q_r_dot, q_r, q)
        body_s = j.T @ s  # J^-1 s, J being a rotation
        tau = phi @ self.theta - self.k_d * body_s  # Eq. 24
        self._before = self.theta
        self.theta = self.theta - dt * self.gamma * (phi.T @ body_s)  # Eq. 25
        return Command(tau, q_r)
