"""The sliding-mode dynamic controller with its adaptive term (Eqs. 5-9), made consistent.

What is printed, and why it cannot be used as is
------------------------------------------------
Eq. 5 defines s = e_c' + 2 Lambda e_c + Lambda^2 int e_c with e_c = q_c' - q', an *acceleration* error;
s' would then need q'' and q''', and Eq. 6's equivalent control, M_hat (q_c' + e_c''/(2 Lambda) +
Lambda/2 e_c) + C_hat q + D_hat q + g_hat, is Eq. 5 divided by 2 Lambda and solved for q' as if e_c''
were known. Neither can be evaluated from measured q.

The consistent version used here
--------------------------------
Take the velocity error e_c = q_c - q and its integrals eps = int e_c, zeta = int eps. The Slotine & Li
surface with integral action and Eq. 5's polynomial (d/dt + Lambda)^2, applied to zeta, is

    s = e_c + 2 Lambda eps + Lambda^2 zeta                                        (Eq. 5, consistent)

i.e. Eq. 5 with every term integrated once. Its derivative contains q' only, where Eq. 1 acts:

    s' = a_r - q',   a_r = q_c' + 2 Lambda e_c + Lambda^2 eps      (the reference acceleration)
    M s' = M a_r + C(q) q + D q + g - tau.

Equivalent control (Eq. 6, consistent): tau_eq = M_hat a_r + C_hat(q) q + D_hat q + g_hat makes s' = 0
for an exact model. With the adaptive term of Eq. 7 the total law is (Eq. 9)

    tau = tau_eq + tau_est + (K + C_hat(q) / (2 Lambda)) s,      tau_est' = Gamma s   (Eq. 8).

Why it converges: let Delta be the lumped uncertainty (model error, and thrust the allocator could not
deliver), so M s' = Delta - tau_est - (K + C_hat / (2 Lambda)) s. With L = 1/2 s^T M s +
1/2 (Delta - tau_est)^T Gamma^-1 (Delta - tau_est) and Delta slowly varying, Eq. 8 gives
L' = -K s^T s - s^T C_hat s / (2 Lambda) = -K s^T s, because C(q) is skew-symmetric: Eq. 7's
C_hat / (2 Lambda) term does no work, so it is kept as printed. s -> 0 then means
zeta'' + 2 Lambda zeta' + Lambda^2 zeta -> 0, a double pole at -Lambda, so e_c -> 0.

q_c' comes from the analytic derivative of the velocity law (``controllers.velocity``), never from a
difference of measurements. eps, zeta and tau_est advance by forward Euler at the sample time.
"""

from __future__ import annotations

import numpy as np

from plant.dynamics import coriolis_matrix, damping_matrix, mass_matrix
from plant.parameters import OdinParameters


def sliding_surface(e_c: np.ndarray, eps: np.ndarray, zeta: np.ndarray, lam: float) -> np.ndarray:
    """Eq. 5 (consistent): s = e_c + 2 Lambda int e_c + Lambda^2 int int e_c."""
    return e_c + 2.0 * lam * eps + lam * lam * zeta


def reference_acceleration(q_c_dot: np.ndarray, e_c: np.ndarray, eps: np.ndarray, lam: float) -> np.ndarray:
    """a_r = q_c' + 2 Lambda e_c + Lambda^2 int e_c, so that s' = a_r - q'."""
    return q_c_dot + 2.0 * lam * e_c + lam * lam * eps


class SlidingMode:
    """The inner loop of Fig. 2: tracks a velocity command q_c with Eq. 9; state eps, zeta, tau_est.

    ``model`` supplies M_hat, C_hat, D_hat (g_hat = 0 in the horizontal plane); ``gain`` is K,
    ``lam`` Lambda and ``gamma`` Gamma of Eqs. 5-9, scalars applied to every axis.
    """

    def __init__(self, model: OdinParameters, *, gain: float, lam: float, gamma: float) -> None:
        if not (gain >= 0.0 and lam > 0.0 and gamma >= 0.0):
            raise ValueError(
                f"need K >= 0, Lambda > 0, Gamma >= 0; got K={gain}, Lambda={lam}, Gamma={gamma}"
            )
        self.model = model
        self.gain, self.lam, self.gamma = float(gain), float(lam), float(gamma)
        self._mass = mass_matrix(model)
        self._damping = damping_matrix(model)
        self.reset()

    def reset(self) -> None:
        self.eps = np.zeros(3)
        self.zeta = np.zeros(3)
        self.tau_est = np.zeros(3)
        self._before = (self.eps, self.zeta, self.tau_est)

    def hold(self) -> None:
        """Undo the last step's integration (conditional-integration anti-windup)."""
        self.eps, self.zeta, self.tau_est = self._before

    def force(self, q: np.ndarray, q_c: np.ndarray, q_c_dot: np.ndarray, dt: float) -> np.ndarray:
        """tau of Eq. 9 for the measured q; then advance eps, zeta and tau_est (Eq. 8) by ``dt``."""
        e_c = q_c - q
        s = sliding_surface(e_c, self.eps, self.zeta, self.lam)
        a_r = reference_acceleration(q_c_dot, e_c, self.eps, self.lam)
        coriolis = coriolis_matrix(q, self.model)
        tau_eq = self._mass @ a_r + coriolis @ q + self._damping @ q  # Eq. 6, consistent
        tau = tau_eq + self.tau_est + self.gain * s + coriolis @ s / (2.0 * self.lam)  # Eqs. 7, 9
        self._before = (self.eps, self.zeta, self.tau_est)
        self.zeta = self.zeta + dt * self.eps
        self.eps = self.eps + dt * e_c
        self.tau_est = self.tau_est + dt * self.gamma * s  # Eq. 8
        return tau
