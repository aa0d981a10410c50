"""The common Allocator interface and its results.

An allocator maps a normalised demand ``tau`` (k,) to normalised thrusts ``T`` (m,) in [-1, 1] for the
effectiveness matrix ``B`` (k x m, Eq. 12) and thruster weights ``w`` (Eq. 14), so that, where possible,
``B diag(w) T = tau`` (Eq. 16). The base class owns everything every method shares: input checks, the
bound guard, ``achieved``, ``feasible``, timing and batching. A method implements :meth:`Allocator._solve`
(and, where it can vectorise, :meth:`Allocator._solve_many`).
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np
import pandas as pd

from allocators.errors import OptionError
from allocators.odin import ODIN_EFFECTIVENESS
from allocators.validation import check_demand, check_demands, check_effectiveness, check_weights

#: How far a solver's answer may overshoot the bounds (round-off) before it counts as a failure.
BOUND_SLACK = 1e-7
#: |T_i| at or above 1 - SATURATION_TOL counts as saturated.
SATURATION_TOL = 1e-9


@dataclass(frozen=True)
class Allocation:
    """One allocation. ``achieved`` is B diag(w) thrust (Eq. 16), what the vehicle really gets."""

    thrust: np.ndarray
    achieved: np.ndarray
    demand: np.ndarray
    weights: np.ndarray
    feasible: bool
    saturated: np.ndarray
    status: str
    method: str
    iterations: int
    solve_time: float

    @property
    def unallocated(self) -> np.ndarray:
        """The part of the demand the thrusters do not deliver, demand - achieved."""
        return self.demand - self.achieved


@dataclass(frozen=True)
class AllocationBatch:
    """N allocations as arrays: the fields of :class:`Allocation` with a leading axis of length N."""

    thrust: np.ndarray
    achieved: np.ndarray
    demand: np.ndarray
    weights: np.ndarray
    feasible: np.ndarray
    saturated: np.ndarray
    status: np.ndarray
    method: str
    iterations: np.ndarray
    solve_time: np.ndarray

    def __len__(self) -> int:
        return self.thrust.shape[0]

    def __getitem__(self, row: int) -> Allocation:
        return Allocation(
            thrust=self.thrust[row],
            achieved=self.achieved[row],
            demand=self.demand[row],
            weights=self.weights[row],
            feasible=bool(self.feasible[row]),
            saturated=self.saturated[row],
            status=str(self.status[row]),
            method=self.method,
            iterations=int(self.iterations[row]),
            solve_time=float(self.solve_time[row]),
        )

    @property
    def unallocated(self) -> np.ndarray:
        return self.demand - self.achieved

    def to_frame(self) -> pd.DataFrame:
        """One row per allocation, vector fields spread over columns ``thrust_1 .. thrust_m`` etc."""
        columns: dict[str, np.ndarray] = {}
        for field in ("demand", "achieved", "thrust", "weights"):
            values = getattr(self, field)
            for j in range(values.shape[1]):
                columns[f"{field}_{j + 1}"] = values[:, j]
        columns.update(
            feasible=self.feasible,
            status=self.status,
            iterations=self.iterations,
            solve_time=self.solve_time,
        )
        frame = pd.DataFrame(columns)
        frame.insert(0, "method", self.method)
        return frame


class Solution(NamedTuple):
    """What a method hands back to the base class before the shared bookkeeping."""

    thrust: np.ndarray
    status: str
    iterations: int = 0


class BatchSolution(NamedTuple):
    thrust: np.ndarray
    status: np.ndarray
    iterations: np.ndarray


class Shaped:
    """Anything that holds an effectiveness matrix B (k x m): its DOF and thruster counts."""

    effectiveness: np.ndarray

    @property
    def dofs(self) -> int:
        """k, the rows of B."""
        return self.effectiveness.shape[0]

    @property
    def thrusters(self) -> int:
        """m, the columns of B."""
        return self.effectiveness.shape[1]


class Allocator(Shaped, ABC):
    """Base class of every allocator: ``allocate(demand, weights)`` and ``allocate_many``.

    Parameters
    ----------
    effectiveness:
        Any k x m normalised effectiveness matrix (k DOFs, m >= k thrusters); ``None`` is Odin's B (Eq. 12).
    tolerance:
        ``feasible`` means max_j |tau_j - achieved_j| <= tolerance.
    """

    name: ClassVar[str] = ""
    #: Whether the method draws random numbers and so takes a ``seed`` option (the QPSO-based ones).
    seeded: ClassVar[bool] = False

    def __init__(self, effectiveness: np.ndarray | None = None, *, tolerance: float = 1e-6) -> None:
        self.effectiveness = check_effectiveness(
            ODIN_EFFECTIVENESS if effectiveness is None else effectiveness
        )
        if not (np.isfinite(tolerance) and tolerance >= 0.0):
            raise OptionError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
        self.tolerance = float(tolerance)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, dofs={self.dofs}, thrusters={self.thrusters})"

    # -- public API -------------------------------------------------------------------------------

    def allocate(self, demand: np.ndarray, weights: np.ndarray | None = None) -> Allocation:
        """Allocate one demand tau (k,) under weights w (m,) in [0, 1]; ``None`` means all healthy."""
        tau = check_demand(demand, self.dofs)
        w = check_weights(weights, self.thrusters)
        start = time.perf_counter()
        solution = self._guard(tau, w, self._solve(tau, w))
        elapsed = time.perf_counter() - start
        achieved = self.effectiveness @ (w * solution.thrust)
        return Allocation(
            thrust=solution.thrust,
            achieved=achieved,
            demand=tau,
            weights=w,
            feasible=bool(np.abs(achieved - tau).max() <= self.tolerance),
            saturated=np.abs(solution.thrust) >= 1.0 - SATURATION_TOL,
            status=solution.status,
            method=self.name,
            iterations=solution.iterations,
            solve_time=elapsed,
        )

    def allocate_many(self, demands: np.ndarray, weights: np.ndarray | None = None) -> AllocationBatch:
        """Allocate N demands (N, k); ``weights`` is one (m,) vector for all rows or (N, m), one per row."""
        taus = check_demands(demands, self.dofs)
        w = check_weights(weights, self.thrusters, rows=taus.shape[0])
        start = time.perf_counter()
        batch = self._solve_many(taus, w)
        thrust = np.array(batch.thrust, dtype=float)
        status = np.asarray(batch.status, dtype=object).copy()
        bad = ~np.isfinite(thrust).all(axis=1) | (np.abs(thrust) > 1.0 + BOUND_SLACK).any(axis=1)
        for row in np.flatnonzero(bad):
            guarded = self._guard(taus[row], w[row], Solution(thrust[row], str(status[row])))
            thrust[row], status[row] = guarded.thrust, guarded.status
        np.clip(thrust, -1.0, 1.0, out=thrust)
        elapsed = time.perf_counter() - start
        achieved = np.einsum("km,nm->nk", self.effectiveness, w * thrust)
        rows = taus.shape[0]
        return AllocationBatch(
            thrust=thrust,
            achieved=achieved,
            demand=taus,
            weights=np.array(w),
            feasible=np.max(np.abs(achieved - taus), axis=1, initial=0.0) <= self.tolerance,
            saturated=np.abs(thrust) >= 1.0 - SATURATION_TOL,
            status=status,
            method=self.name,
            iterations=np.asarray(batch.iterations, dtype=int),
            solve_time=np.full(rows, elapsed / max(rows, 1)),
        )

    # -- what a method implements ---------------------------------------------------------------

    @abstractmethod
    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        """Thrust for one checked demand and weights."""

    def _solve_many(self, demands: np.ndarray, weights: np.ndarray) -> BatchSolution:
        """Default batch: one :meth:`_solve` per row. Methods with a closed form override this."""
        solutions = [self._solve(tau, w) for tau, w in zip(demands, weights, strict=True)]
        return BatchSolution(
            thrust=np.array([s.thrust for s in solutions]).reshape(len(solutions), self.thrusters),
            status=np.array([s.status for s in solutions], dtype=object),
            iterations=np.array([s.iterations for s in solutions], dtype=int),
        )

    # -- the shared safety net ------------------------------------------------------------------

    def _guard(self, demand: np.ndarray, weights: np.ndarray, solution: Solution) -> Solution:
        """Never pass on a NaN or out-of-bounds thrust: clip round-off, replace real failures by ``linf``."""
        thrust = np.asarray(solution.thrust, dtype=float)
        peak = np.abs(thrust).max(initial=0.0)  # NaN if any entry is NaN
        if peak <= 1.0 + BOUND_SLACK:
            return Solution(
                np.clip(thrust, -1.0, 1.0) if peak > 1.0 else thrust, solution.status, solution.iterations
            )
        from allocators.linf import exact_linf  # the exact closed form: the fallback of last resort

        safe = exact_linf(self.effectiveness, weights, demand)
        return Solution(
            safe.thrust, f"{solution.status}; fell back to linf: {safe.status}", solution.iterations
        )
