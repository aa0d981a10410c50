"""The Allocator interface: options fixed at ``create``, a :class:`Plan` prepared once per weight vector.

An allocator maps a normalised demand ``tau`` (k,) to normalised thrusts ``T`` (m,) within the bounds
[lower, upper] (default [-1, 1]) for the effectiveness matrix ``B`` (k x m, Eq. 12) and thruster weights
``w`` (Eq. 14), so that, where possible, ``B diag(w) T = tau`` (Eq. 16).

PX4's control allocator configures once and then allocates with a matrix product; this module follows
that model behind a qpsolvers-style facade:

* :meth:`Allocator.prepare` builds a :class:`Plan` for one weight vector: everything that depends only on
  (B, W, bounds), computed once, in read-only arrays, and a solver workspace per thread.
* :meth:`Plan.thrust` is the control-loop call (shape and finiteness checks only); :meth:`Plan.solve` and
  :meth:`Plan.solve_many` return :class:`~allocators.results.Allocation` values.
* :meth:`Allocator.allocate` is the checked convenience call over a small, thread-safe cache of plans.

Every answer of every path passes the shared safety net (:mod:`allocators.guard`): a non-finite thrust,
one outside its bounds, or an exception is replaced by the exact minimum-utilisation answer of
:mod:`allocators.exact`, and the result's ``rescue`` says that the net answered and why.
"""

from __future__ import annotations

import hashlib
import math
import threading
import time
from abc import ABCMeta, abstractmethod
from collections import OrderedDict
from collections.abc import Callable
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from allocators import exact, guard
from allocators.errors import NonFiniteError, OptionError, ShapeError
from allocators.guard import BOUND_SLACK, LARGE_DEMAND, dead_thrust, in_bounds
from allocators.kernel_map import ExactSolver, weighted_map
from allocators.odin import ODIN_EFFECTIVENESS
from allocators.rank import alive, effective_rank
from allocators.results import Allocation, AllocationBatch, BatchSolution, Outcome, Rescue, Solution
from allocators.validation import (
    check_bounds,
    check_box,
    check_demand,
    check_demands,
    check_effectiveness,
    check_weights,
)
from allocators.workspace import PerThread

if TYPE_CHECKING:
    from allocators.solvers.clarabel_ import BoxLP

__all__ = [
    "BOUND_SLACK",
    "LARGE_DEMAND",
    "Allocator",
    "BatchSolution",
    "Plan",
    "Solution",
    "dead_thrust",
    "in_bounds",
]
#: Weights equal after rounding to this step share a cached plan (so float noise does not rebuild it).
WEIGHT_QUANTUM = 1e-9
#: Batches are checked and bookkept in blocks of this many rows (cache-sized; also bounds the temporaries).
BATCH_ROWS = 65_536
#: How many plans ``allocate`` keeps (least recently used first out).
PLAN_CACHE_SIZE = 64

Box = tuple[np.ndarray, np.ndarray]


class Frozen(ABCMeta):
    """Instances refuse attribute assignment once ``__init__`` has returned (options fixed at creation)."""

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        instance = super().__call__(*args, **kwargs)
        object.__setattr__(instance, "_frozen", True)
        return instance


class _Immutable:
    _frozen: bool = False

    def __setattr__(self, key: str, value: object) -> None:
        if self._frozen:
            raise OptionError(
                f"{type(self).__name__} is immutable: options are fixed when it is created "
                f"(tried to set {key!r}); create a new one instead"
            )
        object.__setattr__(self, key, value)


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


def _read_only(array: np.ndarray) -> np.ndarray:
    array = np.array(array, dtype=float)
    array.setflags(write=False)
    return array


class Plan(Shaped, _Immutable, metaclass=Frozen):
    """An allocator prepared for one weight vector: immutable, derived once, safe to share between threads.

    Subclasses compute their derived data in ``__init__`` (after ``super().__init__``) and implement
    :meth:`_solve`; where they can vectorise, :meth:`_solve_many`; where the control-loop call can skip the
    bookkeeping, :meth:`_thrust`.

    Attributes
    ----------
    effectiveness, weights, lower, upper : read-only ndarrays
        B (k x m), w (m,), and the static bounds (m,).
    effective : read-only ndarray
        B diag(w).
    alive : read-only ndarray of bool
        The thrusters the one dead-thruster rule (:func:`allocators.rank.alive`) keeps.
    rank_deficient : bool
        Whether B W has lost rank.
    method : str
        The allocator's registry name.
    """

    weights: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    bounds: Box
    limits: tuple[list[float], list[float]]
    tolerance: float
    method: str
    alive: np.ndarray
    rank_deficient: bool
    _allocator: Allocator
    _common: dict[str, object]

    #: Whether :meth:`_solve` and :meth:`_solve_many` return thrust within the static bounds by
    #: construction (the explicit map clips where rounding could leave them); the safety net's bounds
    #: check is then skipped for static bounds. Per-call boxes are always checked.
    bounded: ClassVar[bool] = False

    def __init__(self, allocator: Allocator, weights: np.ndarray) -> None:
        w = _read_only(weights)
        mask = alive(allocator.effectiveness, w, allocator.column_norms)
        mask.setflags(write=False)
        rank_deficient = allocator.loses_rank(mask)
        vars(self).update(  # one update, not a dozen checked setattr calls: a plan per weight vector is cheap
            effectiveness=allocator.effectiveness,
            weights=w,
            lower=allocator.lower,
            upper=allocator.upper,
            bounds=allocator.bounds,
            limits=allocator.limits,  # the same, as floats: the net's quick check
            tolerance=allocator.tolerance,
            method=allocator.method,
            _allocator=allocator,  # the safety net answers a batch row under that row's own weights
            alive=mask,
            rank_deficient=rank_deficient,
        )
        # the fields every result of this plan shares (Allocation.assemble)
        self._common = {
            "effectiveness": allocator.effectiveness,
            "rank_deficient": rank_deficient,
            "method": allocator.method,
            "tolerance": allocator.tolerance,
            "excitation": 0.0,  # a plain allocation; allocators.excitation sets its share
        }

    @cached_property
    def effective(self) -> np.ndarray:
        """B diag(w), read-only (derived on first use)."""
        return _read_only(self.effectiveness * self.weights)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(method={self.method!r}, weights={self.weights.tolist()})"

    # -- the control-loop call --------------------------------------------------------------------

    def thrust(self, demand: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Normalised thrust (m,) for one demand: the hot path, checking only shape and finiteness.

        Parameters
        ----------
        demand : array_like (k,)
            The normalised demand tau.
        out : ndarray (m,), optional
            Written in place and returned, to spare an allocation per control step.

        Returns
        -------
        ndarray (m,)
            The same thrust as ``solve(demand).thrust``, finite and within the static bounds.

        Raises
        ------
        ShapeError, NonFiniteError
            For a demand of the wrong shape or with NaN / infinity.

        Notes
        -----
        The safety net checks this path too: a thrust that is not finite and within the static bounds,
        or an exception, sends the call through :meth:`solve`, whose net answers.
        """
        tau = guard.tame(self._checked(demand))
        try:
            thrust = self._thrust(tau)
            safe = thrust.shape == self.lower.shape and guard.within(thrust.tolist(), *self.limits)
        except Exception:  # the checked call below answers through the safety net
            safe = False
        if not safe:
            thrust = self._allocation(tau, None, self.weights).thrust
        if out is None:
            return thrust
        out[:] = thrust
        return out

    def _checked(self, demand: np.ndarray) -> np.ndarray:
        """The hot path's only checks: shape and finiteness (a view, not a copy, where possible)."""
        tau = np.asarray(demand, dtype=float)
        if tau.shape != (self.dofs,):
            raise ShapeError(f"demand must have shape ({self.dofs},), got {tau.shape}")
        if not all(map(math.isfinite, tau.tolist())):  # for k <= 6 a third of np.isfinite(tau).all()
            raise NonFiniteError(f"demand contains NaN or infinity: {tau}")
        return tau

    # -- checked calls ----------------------------------------------------------------------------

    def solve(
        self, demand: np.ndarray, *, lower: np.ndarray | None = None, upper: np.ndarray | None = None
    ) -> Allocation:
        """One checked allocation.

        Parameters
        ----------
        demand : array_like (k,)
            The normalised demand tau.
        lower, upper : array_like (m,) or float, optional
            Per-call bounds (e.g. rate limits T_prev -+ rate dt), intersected with the static bounds. They
            need not contain zero. Methods without an exact way to honour them route to the exact LP of
            :mod:`allocators.exact` and say so in ``fallback``.

        Returns
        -------
        Allocation

        Raises
        ------
        ShapeError, NonFiniteError, BoundsError
            For a malformed demand or per-call bounds that leave a thruster no interval.
        """
        tau = check_demand(demand, self.dofs)
        return self._allocation(tau, check_box(lower, upper, self.lower, self.upper), self.weights)

    def solve_many(self, demands: np.ndarray) -> AllocationBatch:
        """N checked allocations of the rows of ``demands`` (N, k), vectorised where the method allows."""
        taus = check_demands(demands, self.dofs)
        return self._batch(taus, np.broadcast_to(self.weights, (taus.shape[0], self.thrusters)))

    # -- what a method implements -------------------------------------------------------------------

    @abstractmethod
    def _solve(self, demand: np.ndarray, box: Box | None) -> Solution:
        """Thrust for one checked demand; ``box`` the per-call bounds or None for the static ones."""

    def _solve_many(self, demands: np.ndarray) -> BatchSolution:
        """Default batch: one :meth:`_solve` per row. Methods with a closed form override this."""
        return BatchSolution.stack([self._solve(tau, None) for tau in demands], self.thrusters)

    def _thrust(self, demand: np.ndarray) -> np.ndarray:
        """The control-loop thrust; by default ``_solve``'s."""
        return self._solve(demand, None).thrust

    # -- shared pieces ------------------------------------------------------------------------------

    @cached_property
    def box_lp(self) -> PerThread[BoxLP]:
        """The kept per-call-box LP of these weights: a Clarabel workspace per thread, built on first use."""
        from allocators.solvers.clarabel_ import BoxLP  # Clarabel loads only when a box is first asked for

        live = self.effective[:, self.alive]
        low, high = self.lower[self.alive], self.upper[self.alive]
        return PerThread(lambda: BoxLP(live, low, high))

    @cached_property
    def exact_map(self) -> ExactSolver:
        """The exact minimum-utilisation map of these weights and static bounds (derived on first use from
        the layout's cached tables, :func:`allocators.kernel_map.weighted_map`)."""
        return weighted_map(self.effectiveness, self.weights, self.lower, self.upper, self.alive)

    def exact_solution(self, demand: np.ndarray, box: Box | None, fallback: str | None = None) -> Solution:
        """The exact minimum-utilisation answer (:mod:`allocators.exact`): the safety net of every method.

        Static bounds: the explicit map (``direction-preserved`` beyond the attainable set). Per-call
        bounds: the minimum-utilisation LP in the box, by a Clarabel solver kept per plan and thread
        (:class:`allocators.solvers.clarabel_.BoxLP`), and by HiGHS (:func:`allocators.exact.linf_lp`)
        where the box cannot meet the demand (``least-residual``), Clarabel gives up, or B W has lost
        rank. Every method without a per-call path of its own lands here, so they all answer alike.
        """
        if not self.alive.any():
            thrust = np.zeros(self.thrusters) if box is None else dead_thrust(*box)
            return Solution(thrust, Outcome.NO_THRUST, fallback=fallback)
        if box is None:
            thrust, optimum = self.exact_map.solve(demand)
            if in_bounds(thrust, self.lower, self.upper, 0.0):
                outcome = Outcome.DIRECTION_PRESERVED if optimum > 1.0 else Outcome.OPTIMAL
                return Solution(thrust, outcome, fallback=fallback)
            fallback = _joined(fallback, "the explicit map lost its digits: exact LP in the bounds")
        low, high = (self.lower, self.upper) if box is None else box
        live = self.alive
        if box is not None and not self.rank_deficient:
            kept, _ = self.box_lp.get().solve(demand, low[live], high[live])
            if kept is not None:  # else the box cannot meet tau (least residual) or Clarabel gave up
                thrust = dead_thrust(low, high)
                thrust[live] = np.clip(kept, low[live], high[live])
                return Solution(thrust, Outcome.OPTIMAL, fallback=fallback)
        result = exact.linf_lp(
            self.effective[:, live], demand, self.lower[live], self.upper[live], low[live], high[live]
        )
        thrust = dead_thrust(low, high)
        if not result.ok:  # both exact routes failed: command nothing beyond the bounds, and say so
            note = _joined(fallback, f"exact LP {result.status}")
            return Solution(thrust, Outcome.NO_THRUST, fallback=note)
        thrust[live] = np.clip(result.thrust, low[live], high[live])
        outcome = Outcome.OPTIMAL if result.status == "optimal" else Outcome.LEAST_RESIDUAL
        return Solution(thrust, outcome, fallback=fallback)

    def _allocation(self, tau: np.ndarray, box: Box | None, weights: np.ndarray) -> Allocation:
        scaled = guard.tame(tau)
        start = time.perf_counter()
        solution = guard.answer(self, scaled, box, lambda: self._solve(scaled, box))
        return self._result(solution, tau, weights, box, time.perf_counter() - start)

    def _result(
        self, solution: Solution, tau: np.ndarray, weights: np.ndarray, box: Box | None, elapsed: float
    ) -> Allocation:
        """The :class:`Allocation` of a checked ``solution`` for demand ``tau``."""
        outcome = solution.outcome
        return Allocation.assemble(
            self._common,
            thrust=solution.thrust,
            demand=tau,
            weights=weights,
            outcome=outcome if type(outcome) is Outcome else Outcome(outcome),
            fallback=solution.fallback,
            stage=solution.stage,
            rescue=solution.rescue,
            iterations=int(solution.iterations),
            solve_time=elapsed,
            bounds=self.bounds if box is None else box,
        )

    def _plans_of(self, weights: np.ndarray) -> Callable[[int], Plan]:
        """Row i's plan under its own weights ``weights[i]`` (the allocator's plan cache)."""
        plans = self._allocator._plans
        return lambda row: plans(weights[row])

    def _batch(
        self,
        taus: np.ndarray,
        weights: np.ndarray,
        solve: Callable[[np.ndarray, np.ndarray], BatchSolution] | None = None,
    ) -> AllocationBatch:
        """The checked batch, in blocks of :data:`BATCH_ROWS` so that every array stays in cache.

        ``solve(demands, weights)`` replaces :meth:`_solve_many` for rows that carry their own weights
        (``Linf``'s batched closed form). Every block passes the safety net (:func:`guard.answer_many`).
        """
        rows, m = taus.shape[0], self.thrusters
        thrust = np.empty((rows, m))
        outcome, iterations = np.empty(rows, dtype=np.int8), np.empty(rows, dtype=int)
        fallback, stage = np.full(rows, None, dtype=object), np.full(rows, None, dtype=object)
        rescue = np.empty(rows, dtype=np.int8)
        start = time.perf_counter()
        for first in range(0, rows, BATCH_ROWS):
            block = slice(first, first + BATCH_ROWS)
            scaled, own = guard.tame(taus[block]), weights[block]
            if solve is None:
                batch = guard.answer_many(self, scaled, self._solve_many)
            else:
                batch = guard.answer_many(self, scaled, _rows_of(solve, own), self._plans_of(own))
            thrust[block], outcome[block], iterations[block] = batch.thrust, batch.outcome, batch.iterations
            fallback[block], stage[block], rescue[block] = batch.fallback, batch.stage, batch.rescue
        elapsed = time.perf_counter() - start
        return self._batch_of(taus, weights, thrust, outcome, iterations, fallback, stage, rescue, elapsed)

    def _coded_batch(
        self,
        taus: np.ndarray,
        weights: np.ndarray,
        solve: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
        row_plan: Callable[[int], Plan] | None = None,
        otherwise: Callable[[], AllocationBatch] | None = None,
    ) -> AllocationBatch:
        """The checked batch of a method whose batch call checks its own rows: ``solve(taus)`` gives
        (thrust (N, m), codes (N,) int8), each row's :class:`Outcome` code or
        :data:`allocators.kernel.UNSAFE_CODE` where the thrust is not finite and within the static bounds
        (``linf``'s compiled kernel checks in the pass that computes the thrust). Those rows go to the
        safety net (:func:`guard.checked`, under the row's plan ``row_plan(i)``, default this one), which
        records why; if the call raises, ``otherwise()`` answers instead (default :meth:`_batch`, whose net
        solves row by row if the method's batch raises again). Fields that no row changed are
        shared read-only arrays (``np.broadcast_to``), so N rows cost their thrust and codes alone.
        """
        rows = taus.shape[0]
        start = time.perf_counter()
        try:
            thrust, outcome = solve(taus)
        except Exception:  # the generic path, through the net
            return self._batch(taus, weights) if otherwise is None else otherwise()
        unsafe = np.flatnonzero(outcome < 0)
        none = np.broadcast_to(np.array(None, dtype=object), (rows,))
        fallback, stage, rescue = none, none, np.broadcast_to(np.int8(Rescue.NONE), (rows,))
        iterations = np.broadcast_to(np.int64(0), (rows,))
        if unsafe.size:
            fallback, stage, rescue, iterations = (np.array(a) for a in (fallback, stage, rescue, iterations))
            plan_of = row_plan or (lambda _: self)
            for row in unsafe:
                index = int(row)
                wrong = Solution(thrust[index], Outcome.OPTIMAL)
                single = guard.checked(plan_of(index), guard.tame(taus[index]), None, wrong)
                thrust[index], outcome[index], iterations[index] = (
                    single.thrust,
                    single.outcome,
                    single.iterations,
                )
                fallback[index], stage[index], rescue[index] = single.fallback, single.stage, single.rescue
        elapsed = time.perf_counter() - start
        return self._batch_of(taus, weights, thrust, outcome, iterations, fallback, stage, rescue, elapsed)

    def _batch_of(
        self,
        taus: np.ndarray,
        weights: np.ndarray,
        thrust: np.ndarray,
        outcome: np.ndarray,
        iterations: np.ndarray,
        fallback: np.ndarray,
        stage: np.ndarray,
        rescue: np.ndarray,
        elapsed: float,
    ) -> AllocationBatch:
        """The :class:`AllocationBatch` of checked rows; the per-row constants as read-only broadcasts."""
        rows = taus.shape[0]
        shared = weights.strides[0] == 0  # one weight vector broadcast over the rows: no copy of N rows
        kept = np.broadcast_to(weights[0].copy(), weights.shape) if shared and rows else np.array(weights)
        return AllocationBatch(
            thrust=thrust,
            demand=taus,
            weights=kept,
            outcome=outcome,
            rank_deficient=np.broadcast_to(np.bool_(self.rank_deficient), (rows,)),
            fallback=fallback,
            stage=stage,
            rescue=rescue,
            method=self.method,
            iterations=iterations,
            solve_time=np.broadcast_to(elapsed / max(rows, 1), (rows,)),
            effectiveness=self.effectiveness,
            bounds=self.bounds,
            tolerance=self.tolerance,
        )


def _rows_of(
    solve: Callable[[np.ndarray, np.ndarray], BatchSolution], weights: np.ndarray
) -> Callable[[np.ndarray], BatchSolution]:
    """``solve(demands, weights)`` with these rows' weights bound."""
    return lambda demands: solve(demands, weights)


def _joined(first: str | None, second: str) -> str:
    return second if first is None else f"{first}; {second}"


class PlanCache:
    """A thread-safe LRU of plans keyed by the weights rounded to :data:`WEIGHT_QUANTUM` (quantised keys).

    Weights that differ by float noise (1e-12) share one plan; the plan's thrust is then optimal for the
    weights it was built with, and the result's ``achieved`` uses the caller's weights, so the difference
    shows as at most ~1e-9 |T| in ``achieved``, far below any tolerance.
    """

    def __init__(self, allocator: Allocator, size: int = PLAN_CACHE_SIZE) -> None:
        self._allocator = allocator
        self._size = size
        self._entries: OrderedDict[bytes, Plan] = OrderedDict()
        self._recent: dict[bytes, Plan] = {}  # exact weight bytes -> plan, in front of the rounding
        self._lock = threading.Lock()

    def __call__(self, weights: np.ndarray) -> Plan:
        exact = weights.tobytes()
        plan = self._recent.get(exact)  # the same bytes as a recent call: no rounding needed
        if plan is not None:
            return plan
        key = np.rint(np.asarray(weights, dtype=float) / WEIGHT_QUANTUM).astype(np.int64).tobytes()
        with self._lock:
            if len(self._recent) >= self._size:
                self._recent.clear()
            self._recent[exact] = plan = self._lookup(key, weights)
            return plan

    def _lookup(self, key: bytes, weights: np.ndarray) -> Plan:
        """The plan of the rounded key, built if new (the caller holds the lock)."""
        plan = self._entries.get(key)
        if plan is None:
            plan = self._entries[key] = self._allocator.plan_type(self._allocator, weights)
            if len(self._entries) > self._size:
                self._entries.popitem(last=False)
        else:
            self._entries.move_to_end(key)
        return plan


class Allocator(Shaped, _Immutable, metaclass=Frozen):
    """Base class of every allocator: :meth:`prepare`, :meth:`allocate` and :meth:`allocate_many`.

    Parameters
    ----------
    effectiveness : array_like (k, m), optional
        Any normalised effectiveness matrix (k DOFs, m >= k thrusters); ``None`` is Odin's B (Eq. 12).
    bounds : (lower, upper), optional
        Static normalised bounds per thruster, numbers or (m,) arrays with lower_i < 0 < upper_i (a T200
        pushes about 0.8x as hard in reverse). Default [-1, 1], the paper's.
    tolerance : float
        ``feasible`` means max_j |tau_j - achieved_j| <= tolerance.

    Notes
    -----
    Options are fixed at construction: setting an attribute afterwards raises :class:`OptionError`.
    """

    #: The registry name a directly built instance reports; ``create`` sets the name it was asked for.
    name: ClassVar[str] = ""
    #: Whether the method draws random numbers and so takes a ``seed`` option (the QPSO-based ones).
    seeded: ClassVar[bool] = False
    #: The plan class this allocator prepares.
    plan_type: ClassVar[type[Plan]]

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        bounds: tuple[object, object] | None = None,
        tolerance: float = 1e-6,
    ) -> None:
        self.effectiveness = check_effectiveness(
            ODIN_EFFECTIVENESS if effectiveness is None else effectiveness
        )
        if not (np.isfinite(tolerance) and tolerance >= 0.0):
            raise OptionError(f"tolerance must be a finite number >= 0, got {tolerance!r}")
        self.tolerance = float(tolerance)
        self.lower, self.upper = check_bounds(bounds, self.thrusters)
        self.bounds = (self.lower, self.upper)
        self.limits = (self.lower.tolist(), self.upper.tolist())  # as floats: the net's quick check
        norms = np.linalg.norm(self.effectiveness, axis=0)
        norms.setflags(write=False)
        self.column_norms = norms  # ||b_i||, for the dead-thruster rule of every plan
        self.symmetric = bool(np.all(self.lower == -self.upper))
        self._method = self.default_method()
        self._plans = PlanCache(self)
        self._ranks: dict[bytes, bool] = {}
        healthy = np.ones(self.thrusters)
        healthy.setflags(write=False)
        self._healthy = healthy  # weights=None: shared, read-only, so results need no copy of it

    def loses_rank(self, alive: np.ndarray) -> bool:
        """Whether the live columns (mask (m,)) of B span fewer than k DOFs, cached per mask.

        Positive weights scale columns without turning them, so the rank of B W is that of B's live
        columns; :func:`allocators.rank.alive` keeps the weights far enough from 0 for the numerical rank
        to agree (DEAD_TOL against RANK_TOL).
        """
        key = alive.tobytes()
        known = self._ranks.get(key)
        if known is None:
            known = not alive.any() or bool(effective_rank(self.effectiveness[:, alive]) < self.dofs)
            if len(self._ranks) < 4096:
                self._ranks[key] = known
        return known

    def default_method(self) -> str:
        """The registry name of a directly built instance (``create`` overrides it with its own name)."""
        return self.name

    @property
    def method(self) -> str:
        """The registry name this allocator was created under."""
        return self._method

    def __repr__(self) -> str:
        return f"{type(self).__name__}(method={self.method!r}, dofs={self.dofs}, thrusters={self.thrusters})"

    def prepare(self, weights: np.ndarray | None = None) -> Plan:
        """Build a :class:`Plan` for ``weights`` (m,) in [0, 1] (``None``: all healthy).

        Returns
        -------
        Plan
            Immutable; holds everything derived from B, W and the bounds, and its own solver workspace.
        """
        return self.plan_type(self, check_weights(weights, self.thrusters))

    def allocate(
        self,
        demand: np.ndarray,
        weights: np.ndarray | None = None,
        *,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> Allocation:
        """Allocate one demand tau (k,) under weights w (m,) in [0, 1]; ``None`` means all healthy.

        ``lower`` / ``upper`` are per-call bounds (see :meth:`Plan.solve`). The plan for ``weights`` comes
        from a small cache (:class:`PlanCache`).
        """
        tau = check_demand(demand, self.dofs)
        w = self._healthy if weights is None else check_weights(weights, self.thrusters)
        box = None if lower is None and upper is None else check_box(lower, upper, self.lower, self.upper)
        return self._plans(w)._allocation(tau, box, w)

    def allocate_many(self, demands: np.ndarray, weights: np.ndarray | None = None) -> AllocationBatch:
        """Allocate N demands (N, k); ``weights`` is one (m,) vector for all rows or (N, m), one per row.

        Rows are solved per distinct weight vector, one vectorised plan call each.
        """
        taus = check_demands(demands, self.dofs)
        w = check_weights(weights, self.thrusters, rows=taus.shape[0])
        rows = taus.shape[0]
        if rows == 0 or w.strides[0] == 0 or np.all(w == w[0]):  # stride 0: one vector broadcast
            shared = np.ones(self.thrusters) if rows == 0 else w[0]
            return self._plans(shared)._batch(taus, w)
        return self._rows_with_own_weights(taus, w)

    def _rows_with_own_weights(self, taus: np.ndarray, w: np.ndarray) -> AllocationBatch:
        """Rows (N, k) with weights (N, m) of their own: one plan per distinct weight vector."""
        patterns, which = np.unique(w, axis=0, return_inverse=True)
        which = which.ravel()
        parts = [
            self._plans(pattern)._batch(taus[which == i], w[which == i]) for i, pattern in enumerate(patterns)
        ]
        order = np.concatenate([np.flatnonzero(which == i) for i in range(len(patterns))])
        return merge_batches(parts, order, self.method)


def merge_batches(parts: list[AllocationBatch], order: np.ndarray, method: str) -> AllocationBatch:
    """Batches of row groups put back in the original row order (``order`` lists the groups' rows)."""
    inverse = np.empty_like(order)
    inverse[order] = np.arange(order.size)
    names: tuple[str, ...] = ("thrust", "demand", "weights", "outcome", "rescue", "rank_deficient")
    names += ("fallback", "stage", "iterations")
    rows = {name: np.concatenate([getattr(part, name) for part in parts])[inverse] for name in names}
    first = parts[0]  # the same allocator: the same B, bounds and tolerance
    return AllocationBatch(
        method=method,
        solve_time=np.concatenate([part.solve_time for part in parts])[inverse],
        effectiveness=first.effectiveness,
        bounds=first.bounds,
        tolerance=first.tolerance,
        **rows,
    )


def call_seed(seed: int, *arrays: np.ndarray) -> np.random.Generator:
    """A Generator drawn from ``seed`` and the bytes of ``arrays``: a call's random numbers depend only on
    its inputs, so seeded methods answer identically in any call order and from any thread."""
    digest = hashlib.blake2b(b"".join(np.ascontiguousarray(a).tobytes() for a in arrays), digest_size=16)
    return np.random.default_rng([seed, int.from_bytes(digest.digest(), "little")])
