"""``qp-osqp``: the slack QP of :mod:`allocators.solvers.slack_qp` through OSQP's own API, set up once.

Per call only the bounds change (``update(l=..., u=...)``: the demand rows l = u = tau and the thrust
bounds, which close for dead thrusters); a weight change also rewrites the values of B W in place
(``update(Ax=...)``, same sparsity: the pattern is B's, whatever the weights). The solver starts from the
previous solution (``warm_starting``). OSQP's default tolerances leave errors of ~5e-3 in T
(docs/solver-facts.md); eps 1e-7 with solution polishing reaches round-off, hence those defaults.

Note: OSQP 1.x's ``update(Ax=...)`` writes into the data buffer of the matrix given to ``setup``, so the
solver gets a private copy of it.
"""

from __future__ import annotations

import numpy as np
import osqp
from scipy import sparse

from allocators.base import Allocator, Solution
from allocators.linf import Linf, linf_fallback
from allocators.solvers.slack_qp import SLACK_PENALTY, SlackQP


class QpOsqp(Allocator):
    """Minimum-2-norm bounded allocation with a slack, by a kept, warm-started OSQP solver.

    Options: ``rho`` (the slack penalty, *not* OSQP's ADMM step, which OSQP adapts itself), ``eps``
    (OSQP's eps_abs = eps_rel), ``polish``, ``max_iter``, ``warm_start``. A status other than "solved"
    (e.g. the iteration limit) is replaced by the exact ``linf`` answer.
    """

    name = "qp-osqp"

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        rho: float = SLACK_PENALTY,
        eps: float = 1e-7,
        polish: bool = True,
        max_iter: int = 4000,
        warm_start: bool = True,
        tolerance: float = 1e-6,
    ) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        self.qp = SlackQP(self.effectiveness, float(rho))
        k, m = self.dofs, self.thrusters
        healthy = np.ones(m)
        constraints = sparse.csc_matrix(np.vstack([self.qp.equality(healthy), np.eye(m, m + k)]))
        self._pattern = constraints.data.copy()
        columns = np.repeat(np.arange(m + k), np.diff(constraints.indptr))
        # which weight scales each stored entry: w_j for B's entries in [B W, -I], the appended 1 otherwise
        self._scaled_by = np.where((constraints.indices < k) & (columns < m), columns, m)
        lower, upper = self.qp.bounds(healthy)
        self._lower = np.concatenate([np.zeros(k), lower[:m]])
        self._upper = np.concatenate([np.zeros(k), upper[:m]])
        self._weights = healthy
        self._solver = osqp.OSQP()
        self._solver.setup(
            sparse.diags(self.qp.hessian_diagonal, format="csc"),
            np.zeros(m + k),
            constraints.copy(),
            self._lower.copy(),
            self._upper.copy(),
            eps_abs=eps,
            eps_rel=eps,
            polishing=polish,
            max_iter=int(max_iter),
            warm_starting=warm_start,
            verbose=False,
        )
        self._linf = Linf(self.effectiveness)

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        k, m = self.dofs, self.thrusters
        if not np.array_equal(weights, self._weights):
            self._solver.update(Ax=self._pattern * np.append(weights, 1.0)[self._scaled_by])
            self._weights = weights.copy()
        lower, upper = self.qp.bounds(weights)
        self._lower[:k], self._lower[k:] = demand, lower[:m]
        self._upper[:k], self._upper[k:] = demand, upper[:m]
        self._solver.update(l=self._lower, u=self._upper)
        result = self._solver.solve(raise_error=False)
        if result.info.status_val != osqp.SolverStatus.OSQP_SOLVED:
            return linf_fallback(self._linf.plan(weights), demand, f"osqp {result.info.status}")
        return Solution(self.qp.thrust(result.x, weights, demand), "optimal", int(result.info.iter))
