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

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import clarabel
import numpy as np
from scipy import sparse
from scipy.optimize import linprog

from allocators.base import Allocator, BatchSolution, Solution
from allocators.cache import WeightCache
from allocators.rank import RANK_TOL, rank_of_singular_values


@dataclass(frozen=True)
class Breakpoints:
    """The 1-D case as linear maps of the particular solution p, for every pair (i, j) of thrusters.

    ``crossing @ p + offset`` are the m^2 crossing values (a_i |n_j| - a_j |n_i|) / (|n_i| + |n_j|),
    a = sign(n) p (``-inf`` for pairs with a zero n entry), ``shift @ p`` the crossing parameters s_ij.
    The optimum is s_ij at the largest crossing value: one matrix product and an argmax.
    """

    crossing: np.ndarray  # (..., m^2, m)
    offset: np.ndarray  # (..., m^2)
    shift: np.ndarray  # (..., m^2, m)

    @classmethod
    def of(cls, null: np.ndarray) -> Breakpoints:
        n = np.asarray(null, dtype=float)
        m = n.shape[-1]
        size, sign = np.abs(n), np.sign(n)
        active = size > RANK_TOL * np.max(size, axis=-1, keepdims=True)
        valid = active[..., :, None] & active[..., None, :]
        pair = np.where(valid, size[..., :, None] + size[..., None, :], np.inf)[..., None]  # (..., i, j, 1)
        first = np.eye(m)[:, None, :]  # picks p_i: [i, j, l] = delta_il
        second = np.eye(m)[None, :, :]  # picks p_j: [i, j, l] = delta_jl
        sign_i, sign_j = sign[..., :, None, None], sign[..., None, :, None]
        size_i, size_j = size[..., :, None, None], size[..., None, :, None]
        crossing = (sign_i * size_j * first - sign_j * size_i * second) / pair
        shift = -(sign_i * first + sign_j * second) / pair
        offset = np.where(valid, 0.0, -np.inf)
        lead = n.shape[:-1]
        return cls(
            crossing.reshape(*lead, m * m, m), offset.reshape(*lead, m * m), shift.reshape(*lead, m * m, m)
        )

    def composed(self, linear: np.ndarray) -> Breakpoints:
        """The same maps applied after ``p = linear @ tau`` (e.g. the pseudo-inverse): maps of tau."""
        return Breakpoints(self.crossing @ linear, self.offset, self.shift @ linear)

    def parameter(self, x: np.ndarray) -> np.ndarray:
        """The optimal s (..., 1) for inputs x (..., ·) of these maps, vectorised over leading axes."""
        best = (_apply(self.crossing, x) + self.offset).argmax(axis=-1)
        shifts = _apply(self.shift, x)
        return (
            shifts[best, None] if shifts.ndim == 1 else np.take_along_axis(shifts, best[..., None], axis=-1)
        )


def _apply(maps: np.ndarray, x: np.ndarray) -> np.ndarray:
    """maps @ x row by row: one shared (q, m) map as a single matrix product, or stacked (..., q, m)."""
    return x @ maps.T if maps.ndim == 2 else (maps @ x[..., None])[..., 0]


def breakpoint_linf(particular: np.ndarray, null: np.ndarray) -> np.ndarray:
    """argmin over T = p + s n of ||T||_inf, in closed form, vectorised over leading axes.

    ``particular`` is (..., m); ``null`` is (m,) or (..., m), not all zero.
    """
    p = np.asarray(particular, dtype=float)
    return p + Breakpoints.of(null).parameter(p) * np.asarray(null, dtype=float)


def linf_lp_constraints(rows: np.ndarray) -> sparse.csc_matrix:
    """The constraints of  min t  s.t.  R T = rhs, T_i - t <= 0, -T_i - t <= 0  over x = [T; t].

    ``rows`` is R (r x n, full row rank, e.g. U_r^T B W). The result C ((r + 2n) x (n + 1)) reads
    C x = rhs on its first r rows and C x <= 0 on the other 2n: Clarabel's A x + s = b with b = [rhs; 0],
    s in {0}^r x R+^2n, or any solver's lb <= C x <= ub.
    """
    r, n = rows.shape
    eye = sparse.identity(n, format="csc")
    column = sparse.csc_matrix(-np.ones((n, 1)))
    return sparse.vstack(
        [
            sparse.hstack([sparse.csc_matrix(rows), sparse.csc_matrix((r, 1))]),
            sparse.hstack([eye, column]),
            sparse.hstack([-eye, column]),
        ],
        format="csc",
    )


@dataclass
class _LinfLP:
    """The LP of :func:`linf_lp_constraints` solved by Clarabel, kept and re-solved with ``update(b=...)``."""

    rows: np.ndarray  # r x n, full row rank
    solver: clarabel.DefaultSolver = field(init=False)

    def __post_init__(self) -> None:
        r, n = self.rows.shape
        a = linf_lp_constraints(self.rows)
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


def _highs_linf(rows: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """The LP of :func:`linf_lp_constraints` by scipy's HiGHS simplex; ``None`` if it fails too."""
    r, n = rows.shape
    constraints = linf_lp_constraints(rows)
    result = linprog(
        c=np.r_[np.zeros(n), 1.0],
        A_ub=constraints[r:],
        b_ub=np.zeros(2 * n),
        A_eq=constraints[:r],
        b_eq=rhs,
        bounds=[(None, None)] * n + [(0.0, None)],
        method="highs",
    )
    return result.x[:-1] if result.status == 0 else None


#: A min-l-inf solver for one plan: (plan, controllable demand) -> (live thrust, status, iterations).
Minimiser = Callable[["LinfPlan", np.ndarray], tuple[np.ndarray, str, int]]


@dataclass
class LinfPlan:
    """Everything about B W that does not depend on the demand: built once per weight pattern."""

    alive: np.ndarray
    effective: np.ndarray  # k x n_alive
    pinv: np.ndarray  # n_alive x k
    range_basis: np.ndarray  # k x r
    null: np.ndarray  # n_alive x (n_alive - r)
    line: Breakpoints | None = None  # the 1-D case's maps of tau, precomputed
    _lp: _LinfLP | None = None

    @classmethod
    def build(cls, effectiveness: np.ndarray, weights: np.ndarray) -> LinfPlan:
        alive = weights > 0.0
        effective = effectiveness[:, alive] * weights[alive]
        u, sigma, vh = np.linalg.svd(effective, full_matrices=True)
        rank = int(rank_of_singular_values(sigma))
        pinv = (vh[:rank].T / sigma[:rank]) @ u[:, :rank].T
        null = vh[rank:].T
        line = Breakpoints.of(null[:, 0]).composed(pinv) if null.shape[1] == 1 else None
        return cls(alive, effective, pinv, u[:, :rank], null, line)

    @property
    def closed_form(self) -> bool:
        """Whether :meth:`closed_form_thrust` applies: a null space of dimension 0 or 1."""
        return self.null.shape[1] <= 1

    def closed_form_thrust(self, tau: np.ndarray) -> np.ndarray:
        """argmin ||T||_inf s.t. A T = tau for tau (..., k) in range(A), null space of dimension <= 1."""
        particular = tau @ self.pinv.T
        if self.line is None:
            return particular
        return particular + self.line.parameter(tau) * self.null[:, 0]

    @property
    def rank_deficient(self) -> bool:
        return self.range_basis.shape[1] < self.effective.shape[0]

    @property
    def rows(self) -> np.ndarray:
        """U_r^T A (r x n_alive): the equality rows of the LP, of full row rank even when A is not."""
        return self.range_basis.T @ self.effective

    def controllable(self, demand: np.ndarray) -> np.ndarray:
        """The demand projected on range(A), U_r U_r^T tau: what the live thrusters can deliver at all."""
        return self.range_basis @ (self.range_basis.T @ demand) if self.rank_deficient else demand

    def refine(self, live: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """A solver's answer moved back onto A T = tau by the least-norm correction A^+ (tau - A T)."""
        return live + self.pinv @ (tau - self.effective @ live)

    def solve(self, demand: np.ndarray, minimise: Minimiser | None = None) -> Solution:
        """Project, minimise (:meth:`minimise` unless a backend's ``minimise`` is given), keep the direction.

        Dead thrusters get 0; outside the attainable set the minimiser's T* is divided by t* = ||T*||_inf
        (``direction-preserved``); a rank-deficient A is reported as such.
        """
        thrusters = self.alive.size
        if self.range_basis.shape[1] == 0:
            return Solution(np.zeros(thrusters), "rank-deficient: no thrust available")
        live, status, iterations = (minimise or LinfPlan.minimise)(self, self.controllable(demand))
        norm = np.abs(live).max(initial=0.0)
        if norm > 1.0:
            live = live / norm
            status = "direction-preserved" if status == "optimal" else f"{status}, direction-preserved"
        if self.rank_deficient:
            status = f"rank-deficient, {status}"
        thrust = np.zeros(thrusters)
        thrust[self.alive] = live
        return Solution(thrust, status, iterations)

    def minimise(self, tau: np.ndarray) -> tuple[np.ndarray, str, int]:
        """argmin ||T||_inf s.t. A T = tau over the live thrusters, tau in range(A); not yet bounded."""
        if self.closed_form:
            return self.closed_form_thrust(tau), "optimal", 0
        if self._lp is None:
            self._lp = _LinfLP(self.rows)
        rhs = self.range_basis.T @ tau
        live, lp_status, iterations = self._lp.solve(rhs)
        if live is not None:
            return self.refine(live, tau), "optimal", iterations
        live = _highs_linf(self.rows, rhs)  # the interior point gave up: the exact simplex is slower but sure
        if live is not None:
            return self.refine(live, tau), f"optimal (HiGHS; clarabel {lp_status})", iterations
        # keep the minimum-norm solution, scaled by solve(): feasible in any case
        return (
            self.pinv @ tau,
            f"clarabel {lp_status}, HiGHS failed; fell back to the pseudo-inverse",
            iterations,
        )

    def fallback(self, tau: np.ndarray, failure: str) -> tuple[np.ndarray, str, int]:
        """:meth:`minimise` standing in for a backend that failed: status "<failure>; fell back to linf"."""
        live, status, iterations = self.minimise(tau)
        suffix = "" if status == "optimal" else f" ({status})"
        return live, f"{failure}; fell back to linf{suffix}", iterations


def linf_fallback(plan: LinfPlan, demand: np.ndarray, failure: str) -> Solution:
    """The whole ``linf`` answer for a solver that failed (e.g. a QP backend), reported as a fallback."""
    return plan.solve(demand, lambda same, tau: same.fallback(tau, failure))


def linf_optimum(effectiveness: np.ndarray, weights: np.ndarray, demand: np.ndarray) -> float:
    """t* = min ||T||_inf s.t. B W T = tau, without the bounds: tau is attainable exactly when t* <= 1.

    ``inf`` where tau leaves the range of B W (a fault cost a DOF), so no thrust reaches it.
    """
    plan = LinfPlan.build(effectiveness, np.asarray(weights, dtype=float))
    tau = np.asarray(demand, dtype=float)
    reachable = plan.controllable(tau) if plan.range_basis.shape[1] else np.zeros_like(tau)
    if np.linalg.norm(reachable - tau) > 1e-9 * max(1.0, float(np.linalg.norm(tau))):
        return math.inf
    if not reachable.any():
        return 0.0
    live, status, _ = plan.minimise(reachable)
    if not status.startswith("optimal"):  # both LPs failed: the pseudo-inverse norm is not t*
        raise RuntimeError(f"t* unknown: {status}")
    return float(np.abs(live).max(initial=0.0))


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

    def __init__(self, effectiveness: np.ndarray | None = None, *, tolerance: float = 1e-6) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        self.plan = WeightCache(lambda w: LinfPlan.build(self.effectiveness, w))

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
        if plan.rank_deficient or not plan.closed_form:
            return None
        live = plan.closed_form_thrust(demands)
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
        mask = rank_of_singular_values(sigma) == self.dofs
        if not mask.any():
            return None
        u, sigma, vh = u[mask], sigma[mask], vh[mask]
        coefficients = np.einsum("nkr,nk->nr", u, demands[mask]) / sigma
        particular = np.einsum("nrm,nr->nm", vh[:, : self.dofs], coefficients)
        return mask, breakpoint_linf(particular, vh[:, -1])
