"""The neural-network baseline of Sec. 5.3.2: an RBF network controller after Lewis et al. and
Jagannathan & Galan, in the earth-fixed frame.

    tau_eta = f_hat(h) + K_v s - alpha,     f_hat(h) = W_hat^T beta(h)              (Eq. 26)
    tau = J^T(eta) tau_eta

with e = eta_d - eta (heading error wrapped) and the filtered error s = e' + Lambda e. The network
learns online from zero weights, with no offline training (Sec. 5.3), by the standard tuning law with
e-modification (Lewis, Yesildirek & Liu, 1996):

    W_hat' = F beta(h) s^T - kappa F ||s|| W_hat.

The function it has to learn is f = M_eta (eta_d'' + Lambda e') + C_eta, D_eta terms: for Odin, a sphere
with m_xy and d_u = d_v, the earth-fixed dynamics do not depend on psi, so the inputs are
h = (e, e', eta_d', eta_d'') (eta_d itself is left out: it grows without bound on the sinusoid and
does not enter the dynamics).

What the paper leaves open, and our choice:

* K_p and K_v: read as the PD gains of tau_eta, K_v s = K_v e' + K_p e, i.e. Lambda = K_p / K_v = 1.5
  (K_p = 9, K_v = 6 are the paper's, in SI units).
* the basis: per input, Gaussian neurons exp(-(h_i - c)^2 / (2 sigma^2)) at c in {-1, -0.5, 0, 0.5, 1}
  with sigma = 0.5 (12 inputs x 5 = 60 neurons; an additive RBF layer, which can represent the nearly
  linear f above, where a full 12-D grid could not be stored);
* F = 10, kappa = 0.01: a typical learning rate and e-modification of the cited designs;
* alpha = 0: the paper gives no gain for the robustifying term.

With the paper's gains in SI units this controller cannot hold Odin: K_v = 6 N s/m against
m_xy = 187.5 kg is a bandwidth K_v / m_xy = 0.03 /s, so the PD part barely moves the vehicle and the
weight tuning, which acts like an integrator on s, is nearly undamped (the error grows to metres on
the circle). Gains of the vehicle's scale, e.g. K_v = 300, K_p = 450, F = 100, track the circle to
about 1 cm; ``tests/test_closedloop.py`` runs both.
"""

from __future__ import annotations

import numpy as np

from controllers.base import Command, Controller, Reference, posture_error
from plant.dynamics import rotation

#: Centres of the Gaussian neurons on each input axis, and their width sigma.
CENTRES = np.linspace(-1.0, 1.0, 5)
WIDTH = 0.5
INPUTS = 12


def rbf_features(h: np.ndarray, centres: np.ndarray = CENTRES, width: float = WIDTH) -> np.ndarray:
    """beta(h): exp(-(h_i - c_j)^2 / (2 sigma^2)) for every input i and centre j, flattened."""
    return np.exp(-np.square(h[:, None] - centres[None, :]).ravel() / (2.0 * width * width))


class RbfNeuralNetwork(Controller):
    """``rbf-nn``: Eq. 26 with online weight tuning; state W_hat, reset to zero."""

    name = "rbf-nn"

    def __init__(
        self, *, k_p: float = 9.0, k_v: float = 6.0, learning_rate: float = 10.0, leakage: float = 0.01
    ) -> None:
        if not (k_p > 0.0 and k_v > 0.0 and learning_rate >= 0.0 and leakage >= 0.0):
            raise ValueError(
                f"need K_p, K_v > 0 and F, kappa >= 0; got {k_p}, {k_v}, {learning_rate}, {leakage}"
            )
        self.k_p, self.k_v = float(k_p), float(k_v)
        self.lam = self.k_p / self.k_v
        self.learning_rate, self.leakage = float(learning_rate), float(leakage)
        super().__init__()

    def reset(self) -> None:
        self.weights = np.zeros((INPUTS * CENTRES.size, 3))
        self._before = self.weights

    def hold(self) -> None:
        self.weights = self._before

    def command(self, eta: np.ndarray, q: np.ndarray, reference: Reference, dt: float) -> Command:
        j = rotation(float(eta[2]))
        e = posture_error(reference.eta, eta)
        e_rate = reference.eta_dot - j @ q
        s = e_rate + self.lam * e
        beta = rbf_features(np.concatenate([e, e_rate, reference.eta_dot, reference.eta_ddot]))
        tau_eta = self.weights.T @ beta + self.k_v * s  # Eq. 26, alpha = 0
        rate = self.learning_rate
        self._before = self.weights
        self.weights = self.weights + dt * rate * (
            np.outer(beta, s) - self.leakage * float(np.linalg.norm(s)) * self.weights
        )
        return Command(j.T @ tau_eta, j.T @ (reference.eta_dot + self.lam * e))
