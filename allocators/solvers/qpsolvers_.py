"""``qp``: the slack QP of :mod:`allocators.solvers.slack_qp` through ``qpsolvers.solve_qp(..., solver=...)``.

Any solver qpsolvers has installed can be named; DAQP (dense, active set) is the default because it is
exact to round-off and one of the fastest through this interface (docs/solver-facts.md: 30-70 us against
1-1.7 ms for the sparse solvers, which pay for a conversion of the bounds on every call). qpsolvers keeps
no state between calls, so only the problem data are built once.
"""

from __future__ import annotations

import numpy as np
import qpsolvers

from allocators.base import Allocator, Solution
from allocators.errors import OptionError, SolverUnavailableError
from allocators.linf import Linf, linf_fallback
from allocators.solvers.slack_qp import SLACK_PENALTY, SlackQP

#: Solvers qpsolvers supports that may be missing here -> the package that brings them.
INSTALL: dict[str, str] = {
    "cvxopt": "cvxopt",
    "ecos": "ecos",
    "gurobi": "gurobipy",
    "mosek": "mosek",
    "piqp": "piqp",
    "proxqp": "proxsuite",
    "qpalm": "qpalm",
    "qpoases": "qpoases",
    "qpswift": "qpSWIFT",
    "quadprog": "quadprog",
}


class QpSolvers(Allocator):
    """Minimum-2-norm bounded allocation with a slack, solved by ``qpsolvers`` with ``solver`` (default daqp).

    A solver that returns no solution (``solve_qp`` gives None) is replaced by the exact ``linf`` answer.
    """

    name = "qp"

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        solver: str = "daqp",
        rho: float = SLACK_PENALTY,
        tolerance: float = 1e-6,
    ) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        if solver not in qpsolvers.available_solvers:
            available = ", ".join(qpsolvers.available_solvers)
            if solver in INSTALL:
                raise SolverUnavailableError(
                    f"qpsolvers knows {solver!r} but it is not installed here "
                    f"(pip install {INSTALL[solver]}); available here: {available}"
                )
            raise OptionError(f"qpsolvers has no solver {solver!r}; available here: {available}")
        self.solver = solver
        self.qp = SlackQP(self.effectiveness, float(rho))
        self._hessian = np.diag(self.qp.hessian_diagonal)
        self._linear = np.zeros(self.thrusters + self.dofs)
        self._linf = Linf(self.effectiveness)

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        lower, upper = self.qp.bounds(weights)
        x = qpsolvers.solve_qp(
            self._hessian,
            self._linear,
            A=self.qp.equality(weights),
            b=demand,
            lb=lower,
            ub=upper,
            solver=self.solver,
        )
        if x is None:
            failure = f"qpsolvers {self.solver} found no solution"
            return linf_fallback(self._linf.plan(weights), demand, failure)
        return Solution(self.qp.thrust(x, weights, demand), "optimal")
