"""The bounded minimum-2-norm allocation with a slack, shared by ``qp``, ``qp-osqp`` and ``casadi`` (qp):

    minimise ||T||^2 + rho ||sigma||^2   subject to   B W T - sigma = tau,   -1 <= T_i <= 1,

over x = [T; sigma] (m + k). Dead thrusters (w_i = 0) are bounded to T_i = 0. The slack sigma keeps the QP
feasible for every demand: outside the attainable set it takes the part of tau the thrusters cannot give
(a weighted least-squares compromise, not the direction-preserving answer of ``linf``).

With a finite rho the slack is never exactly zero. Where no bound is active the solution is the damped
least-squares T = A^T (A A^T + I / rho)^-1 tau (A = B W), whose residual is A T - tau =
-(I / rho) (A A^T + I / rho)^-1 tau, about |tau| / (rho sigma_min(A)^2). As rho grows the solution tends to
the exact min ||T||^2 s.t. B W T = tau, |T_i| <= 1 (Eq. 16's weighted pseudo-inverse when that lies in
bounds), but the QP grows ill-conditioned where the slack is large. Measured on Odin, a 6 x 3 and an
8 x 6 layout with random faults:

* rho = 1e6 (the default): the raw solution misses attainable demands by up to ~1.3e-5, more than the
  1e-6 ``tolerance`` that decides ``feasible``; the polish of :meth:`SlackQP.thrust` removes that
  residual wherever the active set is right. DAQP, OSQP and qpOASES agree to ~1e-8 on unattainable
  demands.
* rho = 1e9-1e10: attainable demands are met to ~1e-8-1e-9, but on unattainable ones DAQP returns no
  solution for 35-45% of them (at 1e10) and OSQP's "solved" answers differ from the others' by up to 0.6
  in T (at >= 1e8): the min ||T||^2 part is lost next to rho ||sigma||^2.

So the default keeps rho moderate for robustness and recovers exactness by the polish.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from allocators.base import Shaped
from allocators.errors import OptionError

#: The default slack penalty rho (see the module docstring for the trade-off).
SLACK_PENALTY = 1e6
#: A polished thrust counts as meeting the demand when max_j |tau_j - (B W T)_j| is below this.
POLISHED = 1e-12


@dataclass(frozen=True)
class SlackQP(Shaped):
    """The QP's data for one effectiveness matrix B (k x m); the objective is 1/2 x^T H x, H diagonal."""

    effectiveness: np.ndarray
    rho: float = SLACK_PENALTY

    def __post_init__(self) -> None:
        if not (np.isfinite(self.rho) and self.rho > 0.0):
            raise OptionError(f"the slack penalty rho must be a positive finite number, got {self.rho!r}")

    @property
    def hessian_diagonal(self) -> np.ndarray:
        """diag H = [1 ... 1, rho ... rho]: 1/2 x^T H x is half the objective, the same minimiser."""
        return np.concatenate([np.ones(self.thrusters), np.full(self.dofs, self.rho)])

    def equality(self, weights: np.ndarray) -> np.ndarray:
        """[B W, -I] (k x (m + k)): the rows of B W T - sigma = tau."""
        return np.hstack([self.effectiveness * weights, -np.eye(self.dofs)])

    def bounds(self, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds on x: T_i in [-1, 1] for live thrusters, [0, 0] for dead ones; sigma free."""
        alive = (weights > 0.0).astype(float)
        free = np.full(self.dofs, np.inf)
        return np.concatenate([-alive, -free]), np.concatenate([alive, free])

    def thrust(self, x: np.ndarray, weights: np.ndarray, demand: np.ndarray) -> np.ndarray:
        """T out of a solver's x: projected on its bounds, then polished onto B W T = tau if it can be.

        Solvers meet the bounds only to their tolerance (OSQP ~1e-10, qpOASES too with equal bounds) and a
        dead thruster must get exactly 0, hence the clip. The polish is an active-set step: with the
        saturated thrusters held, the free ones F move by A_F^+ (tau - A T). The penalty's stationarity
        puts T_F in the row space of A_F, so where the active set is right this lands exactly on the
        hard-constrained optimum min ||T||^2 s.t. B W T = tau (the residual of order 1 / rho is gone). A
        step that leaves the bounds is clipped and the step repeated with the new active set, at most m
        times. The result is kept only if it meets the demand; an unattainable demand keeps the QP's
        compromise.
        """
        alive = (weights > 0.0).astype(float)
        effective = self.effectiveness * weights
        solved = np.clip(x[: self.thrusters], -alive, alive)
        thrust = solved
        for _ in range(self.thrusters):
            residual = demand - effective @ thrust
            if np.abs(residual).max() <= POLISHED:
                return thrust
            free = (alive > 0.0) & (np.abs(thrust) < 1.0 - 1e-9)
            if not free.any():
                break
            thrust = thrust.copy()
            thrust[free] += _least_norm_step(effective[:, free], residual)
            thrust = np.clip(thrust, -alive, alive)
        return thrust if np.abs(demand - effective @ thrust).max() <= POLISHED else solved


def _least_norm_step(rows: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """A^+ r for A of full row rank via the normal equations A^T (A A^T)^-1 r; least squares otherwise."""
    if rows.shape[1] >= rows.shape[0]:
        try:
            return rows.T @ np.linalg.solve(rows @ rows.T, residual)
        except np.linalg.LinAlgError:
            pass
    return np.linalg.lstsq(rows, residual, rcond=None)[0]
