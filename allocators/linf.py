"""``linf``: exact minimum-utilisation allocation, the provably optimal answer to the paper's QPSO (Eq. 21).

    minimise u(T) = max_i max(T_i / upper_i, T_i / lower_i)   subject to   B W T = tau

With the paper's bounds [-1, 1], u(T) = ||T||_inf (Sec. 4.2.3). The optimum t*(tau) is the gauge of the
attainable zonotope B W [lower, upper], and T* is linear in tau on each facet's cone (the derivation,
degenerate facets included, is in :mod:`allocators.exact`). The structure of that map does not depend on
the weights: :mod:`allocators.kernel` builds it once per effectiveness matrix as flat tables, and a plan
for new weights derives only the facet offsets (:mod:`allocators.kernel_map`). Outside the attainable set
(t* > 1) the answer is T* / t*: by homogeneity the largest attainable multiple of tau, i.e. Durham's
direction-preserving maximum (``direction-preserved``, ``feasible`` False).

With per-call bounds lo <= T <= hi (a rate-limit box that may exclude zero) the map does not apply; the
answer is the shared exact one in the box, :meth:`allocators.base.Plan.exact_solution` (a kept Clarabel
LP, HiGHS where the box cannot meet tau).
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cached_property
from time import perf_counter

import numpy as np

from allocators import guard, kernel, kernel_map
from allocators.base import Allocator, BatchSolution, Box, Plan, Solution, merge_batches
from allocators.errors import NonFiniteError, ShapeError
from allocators.kernel_map import weighted_map
from allocators.rank import Decomposition
from allocators.rank import alive as live_thrusters
from allocators.results import Allocation, AllocationBatch, Outcome, Rescue
from allocators.validation import check_demand, check_weights


class LinfPlan(Plan):
    """The exact map for one weight vector: offsets derived from the layout's cached tables, then
    :meth:`thrust` is one descent of the tables (compiled where numba is installed)."""

    bounded = True  # the map scales and clips, so its answers are within the static bounds

    def __init__(self, allocator: Linf, weights: np.ndarray) -> None:
        super().__init__(allocator, weights)
        self.map = weighted_map(
            self.effectiveness, self.weights, self.lower, self.upper, self.alive, allocator.structure
        )
        vars(self)["exact_map"] = self.map  # the net's exact map is this one (Plan.exact_map, cached)
        self.live = bool(self.alive.any())
        tables = self.map if isinstance(self.map, kernel_map.TableMap) and self.live else None
        self._tables = tables
        self._into = None if tables is None else tables.into

    def thrust(self, demand: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """As :meth:`Plan.thrust`; with the compiled kernel its checks run inside the kernel."""
        into = self._into
        if into is None:
            return super().thrust(demand, out)
        tau = np.asarray(demand, dtype=float)
        if tau.shape != (self.dofs,):
            raise ShapeError(f"demand must have shape ({self.dofs},), got {tau.shape}")
        direct = out is not None and out.shape == (self.thrusters,) and out.dtype == np.float64
        target = out if direct and out is not None and out.flags.c_contiguous else None
        thrust = np.empty(self.thrusters) if target is None else target
        optimum = into(tau, thrust)
        if not optimum >= 0.0:  # NaN: NaN or infinity in the demand; UNSAFE: the kernel's check failed
            if optimum != optimum:
                raise NonFiniteError(f"demand contains NaN or infinity: {tau}")
            return super().thrust(demand, out)  # through the net
        if out is not None and target is None:
            out[:] = thrust
            return out
        return thrust

    def checked(self, demand: object, weights: np.ndarray) -> Allocation:
        """``allocate(demand, weights)`` with static bounds in one compiled call: the kernel computes the
        thrust and checks it (finite, within the bounds); a thrust that fails goes to the safety net
        (:func:`guard.checked`), which records why. Only for plans with a compiled table map."""
        try:
            tau = np.array(demand, dtype=float)  # a copy: results must not share memory with the input
        except (TypeError, ValueError):
            tau = check_demand(demand, self.dofs)  # raises, naming the input
        if tau.shape != (self.dofs,):
            check_demand(demand, self.dofs)  # raises, naming the input
        thrust = np.empty(self.thrusters)
        into = self._into
        assert into is not None
        start = perf_counter()
        optimum = into(tau, thrust)
        elapsed = perf_counter() - start
        if optimum >= 0.0:
            return Allocation.assemble(
                self._common,
                thrust=thrust,
                demand=tau,
                weights=weights,
                outcome=_DIRECTION_PRESERVED if optimum > 1.0 else _OPTIMAL,
                fallback=None,
                stage=None,
                rescue=Rescue.NONE,
                iterations=0,
                solve_time=elapsed,
                bounds=self.bounds,
            )
        tau = check_demand(tau, self.dofs)  # NaN: the demand held NaN or infinity, named here
        start = perf_counter()
        solution = guard.checked(self, guard.tame(tau), None, Solution(thrust, Outcome.OPTIMAL))
        return self._result(solution, tau, weights, None, elapsed + perf_counter() - start)

    def _thrust(self, demand: np.ndarray) -> np.ndarray:
        if not self.live:
            return np.zeros(self.thrusters)
        return self.map.solve(demand)[0]

    def _solve(self, demand: np.ndarray, box: Box | None) -> Solution:
        if box is not None and np.array_equal(box[0], self.lower) and np.array_equal(box[1], self.upper):
            box = None  # a per-call box equal to the static bounds is no box: the same answer as without
        if box is None and self.map.explicit and self.live:
            thrust, optimum = self.map.solve(demand)
            return Solution(thrust, Outcome.DIRECTION_PRESERVED if optimum > 1.0 else Outcome.OPTIMAL)
        if box is not None and self.live and self.rank_deficient:
            demand = self._decomposition.controllable(demand)  # what the live thrusters can deliver at all
        return self.exact_solution(demand, box)

    @cached_property
    def _decomposition(self) -> Decomposition:
        return Decomposition(self.effective[:, self.alive])

    def _solve_many(self, demands: np.ndarray) -> BatchSolution:
        if not self.live:
            return BatchSolution.uniform(np.zeros((demands.shape[0], self.thrusters)), Outcome.NO_THRUST)
        thrust, optimum = self.map.solve_many(demands)
        return BatchSolution.uniform(thrust, _codes(optimum))

    def _batch(
        self,
        taus: np.ndarray,
        weights: np.ndarray,
        solve: Callable[[np.ndarray, np.ndarray], BatchSolution] | None = None,
    ) -> AllocationBatch:
        """One weight vector over the tables: one pass computes and checks every row
        (:meth:`Plan._coded_batch`); otherwise :meth:`Plan._batch`."""
        tables = self._tables
        if solve is not None or tables is None:
            return super()._batch(taus, weights, solve)
        return self._coded_batch(
            taus, weights, tables.solve_codes, otherwise=lambda: super(LinfPlan, self)._batch(taus, weights)
        )


_OPTIMAL, _DIRECTION_PRESERVED = Outcome.OPTIMAL, Outcome.DIRECTION_PRESERVED


def _codes(optimum: np.ndarray) -> np.ndarray:
    return np.where(optimum > 1.0, np.int8(Outcome.DIRECTION_PRESERVED), np.int8(Outcome.OPTIMAL))


class Linf(Allocator):
    """``linf``: exact minimum-utilisation allocation with direction-preserving saturation.

    Parameters
    ----------
    effectiveness, bounds, tolerance
        As for :class:`~allocators.base.Allocator`.

    Notes
    -----
    The layout's tables (:func:`allocators.kernel.flat_tables`) are built once per effectiveness matrix;
    ``prepare(weights)`` then only derives the facet offsets. Layouts beyond
    :data:`allocators.kernel.MAX_PLANES`, and weights whose live thrusters lose a DOF, use
    :class:`allocators.exact.ExactMap` instead.
    """

    name = "linf"
    plan_type = LinfPlan

    @cached_property
    def structure(self) -> kernel.Structure | None:
        """The layout's :func:`allocators.kernel.structure` for the static bounds (None: no tables)."""
        return kernel.structure(self.effectiveness, self.lower, self.upper)

    def allocate(
        self,
        demand: np.ndarray,
        weights: np.ndarray | None = None,
        *,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> Allocation:
        """As :meth:`Allocator.allocate`; with static bounds and a compiled table map, one checked kernel
        call (:meth:`LinfPlan.checked`)."""
        if lower is None and upper is None:
            w = self._healthy if weights is None else check_weights(weights, self.thrusters)
            plan = self._plans(w)
            if isinstance(plan, LinfPlan) and plan._into is not None:
                return plan.checked(demand, w)
        return super().allocate(demand, weights, lower=lower, upper=upper)

    def _rows_with_own_weights(self, taus: np.ndarray, w: np.ndarray) -> AllocationBatch:
        """Rows with their own weights: the tables answer every row whose live thrusters keep all DOFs
        (each row's offsets computed as it descends, each row checked in the same pass); the rest go to
        plans per distinct weight vector."""
        alive = live_thrusters(self.effectiveness, w, self.column_norms)  # once, for both calls below
        tabled = kernel_map.table_rows(self.effectiveness, w, self.lower, self.upper, alive)
        if not tabled.any():
            return super()._rows_with_own_weights(taus, w)
        lower, upper = self.lower, self.upper
        healthy = self._plans(np.ones(self.thrusters))  # full rank; only its bookkeeping is used

        def batch(rows: np.ndarray | slice) -> AllocationBatch:
            own, own_alive = w[rows], alive[rows]

            def solve(block: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
                b = self.effectiveness
                return kernel_map.rows_with_own_weights(b, own, lower, upper, block, own_alive)

            generic = super(Linf, self)._rows_with_own_weights
            return healthy._coded_batch(
                taus[rows], own, solve, healthy._plans_of(own), otherwise=lambda: generic(taus[rows], own)
            )

        if tabled.all():  # no rows to merge back
            return batch(slice(None))
        parts = [batch(tabled), super()._rows_with_own_weights(taus[~tabled], w[~tabled])]
        return merge_batches(
            parts, np.concatenate([np.flatnonzero(tabled), np.flatnonzero(~tabled)]), self.method
        )
