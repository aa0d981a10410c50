"""The paper's cascaded tracking controller (Fig. 2): a virtual velocity law, then sliding-mode dynamics.

Outer loop: the filtered backstepping law of Eq. 4, whose error term is the output V of one shunting
filter per error component (Eq. 3), or with ``filtered=False`` plain backstepping (Eq. 2, E = e) for
comparison. Inner loop: the sliding-mode controller with adaptive term of Eqs. 5-9
(``controllers.sliding_mode``), tracking q_c with q_c' from the law's analytic derivative.

Gains: the paper's Sec. 5.3 values K = 20, k = 2, k_psi = 2, A = 2, B = 1, D = 1 are the defaults.
The paper gives neither Lambda nor the Gamma of Eq. 8 (its Gamma = 1 belongs to the adaptive
baseline). We take Lambda = 3: the inner velocity loop's double pole at -Lambda then sits well above the
outer loop's rate (k B / A = 1 /s for small errors through the filter, k = 2 /s without it), the usual
separation for a cascade. Gamma = 1 N/(m/s)/s as the paper's only printed Gamma; Eq. 5's integral
terms already give the loop integral action, so tau_est is a slow correction.

:meth:`hold` (anti-windup, called by the closed loop when the allocator cannot deliver tau) keeps
eps, zeta and tau_est; the shunting filter needs none, its output being bounded by construction.
"""

from __future__ import annotations

import numpy as np

from controllers.base import Command, Controller, Reference, posture_error
from controllers.shunting import shunting_rate, shunting_step
from controllers.sliding_mode import SlidingMode
from controllers.velocity import velocity_command, velocity_command_rate
from plant.dynamics import rotation
from plant.parameters import ODIN, OdinParameters


class Cascaded(Controller):
    """``cascaded`` (Eq. 4 + Eqs. 5-9, the paper's); ``filtered=False``: ``backstepping-smc`` (Eq. 2)."""

    name = "cascaded"

    def __init__(
        self,
        model: OdinParameters = ODIN,
        *,
        filtered: bool = True,
        k: float = 2.0,
        k_psi: float = 2.0,
        a: float = 2.0,
        b: float = 1.0,
        d: float = 1.0,
        gain: float = 20.0,
        lam: float = 3.0,
        gamma: float = 1.0,
    ) -> None:
        if not (a > 0.0 and b > 0.0 and d > 0.0):
            raise ValueError(f"the shunting constants A, B, D must be positive, got {a}, {b}, {d}")
        self.filtered = filtered
        self.k, self.k_psi = float(k), float(k_psi)
        self.a, self.b, self.d = float(a), float(b), float(d)
        self.dynamics = SlidingMode(model, gain=gain, lam=lam, gamma=gamma)
        super().__init__()

    def reset(self) -> None:
        self.v = np.zeros(3)  # the shunting filters' outputs V_x, V_y, V_psi
        self.dynamics.reset()

    def hold(self) -> None:
        self.dynamics.hold()

    def command(self, eta: np.ndarray, q: np.ndarray, reference: Reference, dt: float) -> Command:
        psi, r = float(eta[2]), float(q[2])
        e = posture_error(reference.eta, eta)
        if self.filtered:
            error, error_rate = self.v, shunting_rate(self.v, e, self.a, self.b, self.d)
        else:
            error, error_rate = e, reference.eta_dot - rotation(psi) @ q
        e_psi = float(e[2])
        q_c = velocity_command(error, psi, e_psi, reference.q, self.k, self.k_psi)
        q_c_dot = velocity_command_rate(
            error, error_rate, psi, r, e_psi, reference.q, reference.q_dot, self.k, self.k_psi
        )
        tau = self.dynamics.force(q, q_c, q_c_dot, dt)
        if self.filtered:
            self.v = shunting_step(self.v, e, self.a, self.b, self.d, dt)
        return Command(tau, q_c)
