"""``linf-cvxpy``: the minimum-l-infinity LP of Sec. 4.2.3 stated in cvxpy and solved by Clarabel.

    minimise t   subject to   B W T = tau,   -t <= T_i <= t,   T_i = 0 for dead thrusters

The problem is built once, DPP-compliant: the weights w, a dead-thruster mask and the demand tau are
``cp.Parameter`` s, so a new demand or a new weight pattern only re-binds values and cvxpy re-uses its
canonicalisation (rebuilding costs ~3.5x more, docs/solver-facts.md). Everything around the LP is ``linf``'s:
its cached :class:`~allocators.linf.LinfPlan` projects a rank-deficient demand on range(B W), moves the
answer back onto B W T = tau and keeps the direction outside the attainable set (T* / t*,
``direction-preserved``). This allocator is the readable, independent statement of the same optimum;
it costs ~1 ms per call, of which Clarabel's own solve is ~15% (``benchmarks/speed.py``).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from typing import Any

import cvxpy as cp
import numpy as np

from allocators.base import Allocator, Solution
from allocators.linf import Linf, LinfPlan

#: Clarabel's gap and feasibility tolerances (its defaults are 1e-8): tight enough to meet 1e-7 agreement.
CLARABEL_OPTIONS: dict[str, Any] = {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10}


class LinfCvxpy(Allocator):
    """Exact minimum-l-infinity allocation through one cvxpy problem re-solved with Clarabel.

    ``solver_options`` go to ``Problem.solve`` (default :data:`CLARABEL_OPTIONS`). A solve that does not
    end ``optimal`` is replaced by ``linf``'s own answer and the status says so.
    """

    name = "linf-cvxpy"

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        solver_options: Mapping[str, Any] | None = None,
        tolerance: float = 1e-6,
    ) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        k, m = self.effectiveness.shape
        self.solver_options = dict(CLARABEL_OPTIONS if solver_options is None else solver_options)
        self._thrust = cp.Variable(m, name="thrust")
        bound = cp.Variable(name="t")
        self._weights = cp.Parameter(m, nonneg=True, name="weights")
        self._dead = cp.Parameter(m, nonneg=True, name="dead")
        self._demand = cp.Parameter(k, name="demand")
        self.problem = cp.Problem(
            cp.Minimize(bound),
            [
                self.effectiveness @ cp.multiply(self._weights, self._thrust) == self._demand,
                cp.abs(self._thrust) <= bound,
                cp.multiply(self._dead, self._thrust) == 0,
            ],
        )
        self._linf = Linf(self.effectiveness)

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        self._weights.value = weights
        self._dead.value = (weights == 0.0).astype(float)
        return self._linf.plan(weights).solve(demand, self._minimise)

    def _minimise(self, plan: LinfPlan, tau: np.ndarray) -> tuple[np.ndarray, str, int]:
        self._demand.value = tau
        try:
            with warnings.catch_warnings():  # "solution may be inaccurate": reported in status instead
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=cp.CLARABEL, **self.solver_options)
        except cp.error.SolverError as exc:
            return plan.fallback(tau, f"cvxpy/clarabel failed ({exc})")
        iterations = int(self.problem.solver_stats.num_iters or 0)
        if self.problem.status != cp.OPTIMAL:
            return plan.fallback(tau, f"cvxpy/clarabel {self.problem.status}")
        return plan.refine(self._thrust.value[plan.alive], tau), "optimal", iterations
