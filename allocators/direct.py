"""``direct``: Durham's direct allocation, as QCAT's ``dir_alloc`` states it (Durham 1993; Härkegård's QCAT).

    maximise lambda   subject to   B W T = lambda tau,   -1 <= T_i <= 1,   0 <= lambda <= lambda_max

then T / lambda when lambda > 1 (the demand is attainable, and B W T = tau), else T itself: the largest
attainable thrust along the demand's direction (``direction-preserved``, ``feasible`` False). QCAT caps
lambda at lambda_max = 1e4, which keeps the LP bounded for tau = 0. Dead thrusters are left out and a
rank-deficient B W gets the demand projected on its range first, as in ``linf`` (whose plan this reuses).

The LP is solved by Clarabel, kept per problem shape (live thrusters x rank) and re-solved with
``update(A=...)``: tau sits in the constraint *matrix* (the lambda column), so ``update(b=...)`` alone
cannot carry it. Moving tau into b would need the substitution T = lambda u, which turns this LP into
``linf``'s min t s.t. B W u = tau, |u_i| <= t; solving Durham's form as written keeps this allocator an
independent check of that equivalence (and keeps Clarabel's ~80 us per call, against ~2 ms for scipy's
HiGHS, which rebuilds the model on every call).

How it relates to ``linf``: by homogeneity lambda* = 1 / t* (t* = min ||T||_inf s.t. B W T = tau), and
T / lambda* has ||T / lambda*||_inf <= 1 / lambda* = t*, so with these symmetric bounds direct allocation
*does* return a minimum-l-infinity thrust, though not necessarily ``linf``'s one when the optimum is not
unique. It does not minimise ||T||_inf (i) when lambda reaches lambda_max (demands with t* < 1 / lambda_max,
where T / lambda_max is feasible but not minimal), and (ii) in QCAT's general form with asymmetric bounds
u_min != -u_max, where the largest lambda and the smallest l-infinity norm part ways.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import clarabel
import numpy as np
from scipy import sparse

from allocators.base import Allocator, Solution
from allocators.errors import OptionError
from allocators.linf import Linf, LinfPlan
from allocators.validation import check_demand, check_weights

#: QCAT's upper bound on lambda in dir_alloc.
QCAT_MAX_SCALE = 1e4


@dataclass
class DurhamLP:
    """max lambda s.t. R T - lambda rhs = 0, |T_i| <= 1, 0 <= lambda <= max_scale, for R of shape (r, n).

    Clarabel form A x + s = b over x = [T; lambda]; A's first r rows [R, -rhs] are stored densely (explicit
    zeros kept, presolve off) so that ``update(A=...)`` can rewrite them for every demand.
    """

    rows: int
    thrusters: int
    max_scale: float = QCAT_MAX_SCALE
    solver: clarabel.DefaultSolver = field(init=False)

    def __post_init__(self) -> None:
        r, n = self.rows, self.thrusters
        self._matrix = np.zeros((r + 2 * n + 2, n + 1))
        self._matrix[r : r + n, :n] = np.eye(n)
        self._matrix[r + n : r + 2 * n, :n] = -np.eye(n)
        self._matrix[-2:, n] = [-1.0, 1.0]
        b = np.concatenate([np.zeros(r), np.ones(2 * n), [0.0, self.max_scale]])
        q = np.zeros(n + 1)
        q[-1] = -1.0
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False
        settings.input_sparse_dropzeros = False
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-11
        cones = [clarabel.ZeroConeT(r), clarabel.NonnegativeConeT(2 * n + 2)]
        self.solver = clarabel.DefaultSolver(
            sparse.csc_matrix((n + 1, n + 1)), q, self._dense_csc(), b, cones, settings
        )

    def _dense_csc(self) -> sparse.csc_matrix:
        rows, columns = self._matrix.shape
        indices = np.tile(np.arange(rows), columns)
        pointers = np.arange(0, rows * columns + 1, rows)
        return sparse.csc_matrix((self._matrix.ravel(order="F"), indices, pointers))

    def solve(self, rows: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray | None, float, str, int]:
        """(T, lambda*, Clarabel's status, iterations); T is None when Clarabel does not solve it."""
        r, n = self.rows, self.thrusters
        self._matrix[:r, :n] = rows
        self._matrix[:r, n] = -rhs
        self.solver.update(A=self._matrix.ravel(order="F"))
        result = self.solver.solve()
        status = str(result.status)
        if status not in ("Solved", "AlmostSolved"):
            return None, float("nan"), status, int(result.iterations)
        x = np.asarray(result.x)
        return x[:n], float(x[n]), status, int(result.iterations)


class DirectAllocation(Allocator):
    """Durham's direct allocation (see the module docstring); ``max_scale`` is QCAT's cap on lambda."""

    name = "direct"

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        max_scale: float = QCAT_MAX_SCALE,
        tolerance: float = 1e-6,
    ) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        if not (np.isfinite(max_scale) and max_scale > 0.0):
            raise OptionError(f"max_scale must be a positive finite number, got {max_scale!r}")
        self.max_scale = float(max_scale)
        self._linf = Linf(self.effectiveness)
        self._lps: dict[tuple[int, int], DurhamLP] = {}

    def scale_factor(self, demand: np.ndarray, weights: np.ndarray | None = None) -> float:
        """lambda*: the largest lambda <= max_scale with lambda tau attainable (tau on range(B W))."""
        tau = check_demand(demand, self.dofs)
        plan = self._linf.plan(check_weights(weights, self.thrusters))
        return self._durham(plan, plan.controllable(tau))[1]

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        return self._linf.plan(weights).solve(demand, self._minimise)

    def _minimise(self, plan: LinfPlan, tau: np.ndarray) -> tuple[np.ndarray, str, int]:
        """T / lambda*, which solve() divides by its norm when lambda* < 1, giving back T (QCAT's rule)."""
        live, scale, status, iterations = self._durham(plan, tau)
        if live is None:
            return plan.fallback(tau, f"clarabel {status}")
        return plan.refine(live / scale, tau), "optimal", iterations

    def _durham(self, plan: LinfPlan, tau: np.ndarray) -> tuple[np.ndarray | None, float, str, int]:
        rows = plan.rows
        if rows.shape not in self._lps:
            self._lps[rows.shape] = DurhamLP(*rows.shape, max_scale=self.max_scale)
        return self._lps[rows.shape].solve(rows, plan.range_basis.T @ tau)
