"""Exact minimum-l-infinity allocation: the provably optimal answer to the paper's QPSO (Eqs. 21-23).

    minimise ||T||_inf  subject to  B W T = tau                                   (Sec. 4.2.3)

With A = B W restricted to the live thrusters, every solution is T = T0 + N z, T0 = A^+ tau, N a basis
of null(A). Three cases, by the dimension of null(A):

* 0: the solution is unique (Eq. 13's square inverse when m - dead = k).
* 1: the objective max_i |T0_i + s n_i| is convex and piecewise linear in s; its minimum lies where an
  increasing line sigma_i (T0_i + s n_i) meets a decreasing one -sigma_j (T0_j + s n_j)
  (sigma = sign n), i.e. at s_ij = -(a_i + a_j) / (|n_i| + |n_j|) with a = sigma T0, and the optimum is
  the pair with the largest crossing value (a_i |n_j| - a_j |n_i|) / (|n_i| + |n_j|) (LP duality in
  two variables). This is Eq. 23's one-parameter search solved in closed form, for any layout.
* > 1: the LP  min t  s.t.  A T = tau, -t <= T_i <= t,  solved by Clarabel (kept, re-solved with
  ``update``), then projected back onto A T = tau.

Outside the attainable set (optimum t* > 1) the demand's direction is kept: by homogeneity the largest
lambda <= 1 with A T = lambda tau, |T_i| <= 1 is 1 / t* and T* / t* attains it with the least
l-infinity norm, so this *is* Durham's direct allocation, found without a second LP; status
``direction-preserved``, ``feasible`` False. When faults leave A rank-deficient, tau is first projected
on the range of A (the controllable part); status ``rank-deficient``; the rest is ``unallocated``.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import clarabel
import numpy as np
from scipy import sparse

from allocators.base import Allocator, BatchSolution, Solution

#: Singular values below RANK_TOL * max(sigma) count as zero.
RANK_TOL = 1e-10


def breakpoint_linf(particular: np.ndarray, null: np.ndarray) -> np.ndarray:
    """argmin over T = p + s n of ||T||_inf, in closed form, vectorised over leading axes.

    ``particular`` is (..., m); ``null`` is (m,) or (..., m), not all zero.
    """
    p = np.asarray(particular, dtype=float)
    n = np.broadcast_to(np.asarray(null, dtype=float), p.shape)
    m = p.shape[-1]
    size = np.abs(n)
    a = np.sign(n) * p
    active = size > RANK_TOL * np.max(size, axis=-1, keepdims=True)
    pair_size = size[..., :, None] + size[..., None, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        crossing = (a[..., :, None] * size[..., None, :] - a[..., None, :] * size[..., :, None]) / pair_size
        shift = -(a[..., :, None] + a[..., None, :]) / pair_size
    if not active.all():
        crossing = np.where(active[..., :, None] & active[..., None, :], crossing, -np.inf)
    best = np.argmax(crossing.reshape(*p.shape[:-1], m * m), axis=-1)
    s = np.take_along_axis(shift.reshape(*p.shape[:-1], m * m), best[..., None], axis=-1)
    return p + s * n


@dataclass
class _LinfLP:
    """min t s.t. U_r^T A T = U_r^T tau, T_i - t <= 0, -T_i - t <= 0, in Clarabel's form A x + s = b."""

    rows: np.ndarray  # r x n, full row rank
    solver: clarabel.DefaultSolver = field(init=False)

    def __post_init__(self) -> None:
        r, n = self.rows.shape
        eye = sparse.identity(n, format="csc")
        column = sparse.csc_matrix(-np.ones((n, 1)))
        a = sparse.vstack(
            [
                sparse.hstack([sparse.csc_matrix(self.rows), sparse.csc_matrix((r, 1))]),
                sparse.hstack([eye, column]),
                sparse.hstack([-eye, column]),
            ],
            format="csc",
        )
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False
        settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-11
        q = np.zeros(n + 1)
        q[-1] = 1.0
        cones = [clarabel.ZeroConeT(r), clarabel.NonnegativeConeT(2 * n)]
        self._b = np.zeros(r + 2 * n)
        self.solver = clarabel.DefaultSolver(
            sparse.csc_matrix((n + 1, n + 1)), q, a, self._b, cones, settings
        )

    def solve(self, rhs: np.ndarray) -> tuple[np.ndarray | None, str, int]:
        self._b[: rhs.size] = rhs
        self.solver.update(b=self._b)
        result = self.solver.solve()
        status = str(result.status)
        if status not in ("Solved", "AlmostSolved"):
            return None, status, int(result.iterations)
        return np.asarray(result.x[:-1]), status, int(result.iterations)


@dataclass
class LinfPlan:
    """Everything about B W that does not depend on the demand: built once per weight pattern."""

    alive: np.ndarray
    effective: np.ndarray  # k x n_alive
    pinv: np.ndarray  # n_alive x k
    range_basis: np.ndarray  # k x r
    null: np.ndarray  # n_alive x (n_alive - r)
    _lp: _LinfLP | None = None

    @classmethod
    def build(cls, effectiveness: np.ndarray, weights: np.ndarray) -> LinfPlan:
        alive = weights > 0.0
        effective = effectiveness[:, alive] * weights[alive]
        u, sigma, vh = np.linalg.svd(effective, full_matrices=True)
        rank = int(np.sum(sigma > RANK_TOL * sigma.max())) if sigma.size and sigma.max() > 0 else 0
        pinv = (vh[:rank].T / sigma[:rank]) @ u[:, :rank].T
        return cls(alive, effective, pinv, u[:, :rank], vh[rank:].T)

    @property
    def rank_deficient(self) -> bool:
        return self.range_basis.shape[1] < self.effective.shape[0]

    def solve(self, demand: np.ndarray) -> Solution:
        thrusters = self.alive.size
        if self.range_basis.shape[1] == 0:
            return Solution(np.zeros(thrusters), "rank-deficient: no thrust available")
        tau = self.range_basis @ (self.range_basis.T @ demand) if self.rank_deficient else demand
        live, status, iterations = self._minimise(tau)
        norm = np.max(np.abs(live), initial=0.0)
        if norm > 1.0:
            live = live / norm
            status = "direction-preserved" if status == "optimal" else f"{status}, direction-preserved"
        if self.rank_deficient:
            status = f"rank-deficient, {status}"
        thrust = np.zeros(thrusters)
        thrust[self.alive] = live
        return Solution(thrust, status, iterations)

    def _minimise(self, tau: np.ndarray) -> tuple[np.ndarray, str, int]:
        particular = self.pinv @ tau
        dimension = self.null.shape[1]
        if dimension == 0:
            return particular, "optimal", 0
        if dimension == 1:
            return breakpoint_linf(particular, self.null[:, 0]), "optimal", 0
        if self._lp is None:
            self._lp = _LinfLP(self.range_basis.T @ self.effective)
        live, lp_status, iterations = self._lp.solve(self.range_basis.T @ tau)
        if live is None:  # keep the minimum-norm solution, scaled by solve(): feasible in any case
            return particular, f"clarabel {lp_status}; fell back to the pseudo-inverse", iterations
        live = live + self.pinv @ (tau - self.effective @ live)  # back onto A T = tau exactly
        return live, "optimal", iterations


def exact_linf(effectiveness: np.ndarray, weights: np.ndarray, demand: np.ndarray) -> Solution:
    """The minimum-l-infinity thrust for one demand (a pure function; see the module docstring)."""
    return LinfPlan.build(effectiveness, weights).solve(demand)


class Linf(Allocator):
    """``linf``: exact minimum-l-infinity allocation with direction-preserving saturation.

    Plans (SVD, null space, LP) are cached per weight pattern, so a closed loop whose faults are piecewise
    constant pays for them once. ``allocate_many`` is vectorised: one plan for a shared weight vector,
    batched SVDs when each row has its own weights.
    """

    name = "linf"
    cache_size = 64

    def __init__(self, effectiveness: np.ndarray | None = None, *, tolerance: float = 1e-6) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        self._plans: OrderedDict[bytes, LinfPlan] = OrderedDict()

    def plan(self, weights: np.ndarray) -> LinfPlan:
        key = weights.tobytes()
        if key in self._plans:
            self._plans.move_to_end(key)
        else:
            self._plans[key] = LinfPlan.build(self.effectiveness, weights)
            if len(self._plans) > self.cache_size:
                self._plans.popitem(last=False)
        return self._plans[key]

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        return self.plan(weights).solve(demand)

    def _solve_many(self, demands: np.ndarray, weights: np.ndarray) -> BatchSolution:
        rows = demands.shape[0]
        thrust = np.zeros((rows, self.thrusters))
        status = np.full(rows, "optimal", dtype=object)
        iterations = np.zeros(rows, dtype=int)
        if rows and np.all(weights == weights[0]):
            closed = self._closed_form_shared(demands, weights[0])
        else:
            closed = self._closed_form_rowwise(demands, weights)
        if closed is not None:
            mask, values = closed
            norm = np.max(np.abs(values), axis=1)
            over = norm > 1.0
            values[over] /= norm[over, None]
            thrust[mask] = values
            status[np.flatnonzero(mask)[over]] = "direction-preserved"
        else:
            mask = np.zeros(rows, dtype=bool)
        for row in np.flatnonzero(~mask):
            thrust[row], status[row], iterations[row] = self._solve(demands[row], weights[row])
        return BatchSolution(thrust, status, iterations)

    def _closed_form_shared(
        self, demands: np.ndarray, weights: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        plan = self.plan(weights)
        if plan.rank_deficient or plan.null.shape[1] > 1:
            return None
        live = demands @ plan.pinv.T
        if plan.null.shape[1] == 1:
            live = breakpoint_linf(live, plan.null[:, 0])
        values = np.zeros((demands.shape[0], self.thrusters))
        values[:, plan.alive] = live
        return np.ones(demands.shape[0], dtype=bool), values

    def _closed_form_rowwise(
        self, demands: np.ndarray, weights: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Batched SVD of every B diag(w_n); rows of full rank with a 1-D null space are solved at once."""
        if self.thrusters - self.dofs != 1:
            return None
        u, sigma, vh = np.linalg.svd(self.effectiveness[None] * weights[:, None, :], full_matrices=True)
        mask = sigma[:, -1] > RANK_TOL * sigma[:, 0]
        if not mask.any():
            return None
        u, sigma, vh = u[mask], sigma[mask], vh[mask]
        coefficients = np.einsum("nkr,nk->nr", u, demands[mask]) / sigma
        particular = np.einsum("nrm,nr->nm", vh[:, : self.dofs], coefficients)
        return mask, breakpoint_linf(particular, vh[:, -1])
