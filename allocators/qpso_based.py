"""QPSO allocation (Sec. 4.2.3): ``qpso-1d`` (Eq. 23), ``qpso`` (any thruster count), ``hybrid`` (Fig. 6).

All of them solve the paper's problem

    minimise ||T||_inf  subject to  B W T = tau,  -1 <= T_i <= 1                  (Eq. 21, Sec. 4.2.3)

with the search done by :func:`qpso.minimize_many`; this module only poses the problem. A batch is solved
in one vectorised QPSO run per *pattern of dead thrusters* (rows with the same live set share the shape of
the search, whatever their partial weights), never by a Python loop over demands.

Working over the live thrusters, A = B W restricted to w_i > 0, every solution of A T = tau is
T = T0 + N z with T0 = A^+ tau and N an orthonormal basis of null(A) (:class:`AffineSolutions`). If faults
leave A rank-deficient, A^+ tau solves A T = P tau for P the projection on range(A): the controllable part
of the demand is met and the status says ``rank-deficient``.

**The search box.** The optimum T* satisfies ||T*||_inf = t* <= ||T0||_inf =: r, since T0 is itself a
solution. Write any solution as T = T0 + N z; T0 lies in range(A^T), orthogonal to null(A), so
z = N^T T and, by Holder, |z_k| = |N_k . T| <= ||N_k||_1 ||T||_inf. Hence the box
|z_k| <= r ||N_k||_1 contains every solution with ||T||_inf <= r: the optimum always, attainable or not,
and every feasible point (||T||_inf <= 1) whenever T0 is saturated (r > 1), which is when the hybrid
strategy calls QPSO. For qpso-1d the same bound gives |T_j| <= ||T*||_inf <= r, so T_j is searched in
[-r, r]: it contains the paper's box [-1, 1] whenever wpinv saturates, and is narrower when it does not
(still holding the optimum). Unlike a fixed [-1, 1] it also holds the optimum of an unattainable demand,
and it makes the search scale-invariant: a tiny demand is searched in a tiny box.

**Saturation.** If the best thrust found has ||T||_inf > 1 the demand is not attainable; the thrust is
divided by its norm, which keeps the direction of tau (status ``direction-preserved``, as for ``linf``).
Since the box holds the optimum, a converged search makes this T* / t*, the direction-preserving maximum;
``linf`` gives it exactly.

**Determinism.** Each allocator holds one ``numpy.random.Generator`` built from ``seed``. The same seed and
the same sequence of calls give bit-identical results; a batch draws different random numbers than the
same rows allocated one by one, so the two agree to the search's accuracy, not bit for bit. ``seed=None``
draws fresh entropy.

``status`` ``optimal`` means "QPSO's best point, within the bounds": the method is a heuristic, and
``linf`` is the exact reference (tests measure the gap).
"""

from __future__ import annotations

from abc import abstractmethod
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Literal

import numpy as np

import qpso
from allocators.base import Allocator, BatchSolution, Solution
from allocators.errors import EffectivenessError, OptionError
from allocators.pseudo_inverse import PseudoInverse
from allocators.rank import effective_rank, rank_of_singular_values

Parametrisation = Literal["null-space", "penalty"]
PARAMETRISATIONS: tuple[str, ...] = ("null-space", "penalty")
SearchResult = tuple[np.ndarray, np.ndarray, np.ndarray]  # live thrust (N, n), status (N,), iterations (N,)


@dataclass(frozen=True)
class AffineSolutions:
    """Every solution of A T = tau for N rows sharing one live set: T = particular + null @ z (Eq. 16).

    ``particular`` (N, n) is A^+ tau, ``null`` (N, n, q) an orthonormal basis of null(A), for the effective
    matrix A = B W over the n live thrusters; batched SVDs, one per row's weights.
    """

    particular: np.ndarray
    null: np.ndarray
    rank_deficient: bool

    @classmethod
    def build(cls, effective: np.ndarray, demands: np.ndarray) -> AffineSolutions:
        """From the live effective matrices (N, k, n) and the demands (N, k).

        Every row must have the same rank (:func:`_groups` makes them so); it is read off the first row.
        """
        u, sigma, vh = np.linalg.svd(effective, full_matrices=True)
        rank = int(rank_of_singular_values(sigma[0]))
        coefficients = np.einsum("nkr,nk->nr", u[:, :, :rank], demands) / sigma[:, :rank]
        particular = np.einsum("nrm,nr->nm", vh[:, :rank], coefficients)
        return cls(particular, np.swapaxes(vh[:, rank:], 1, 2), rank < effective.shape[1])

    @property
    def radius(self) -> np.ndarray:
        """r = ||T0||_inf per row: the optimum has ||T*||_inf <= r (see the module docstring)."""
        return np.max(np.abs(self.particular), axis=1, initial=0.0)


@dataclass(frozen=True)
class OneParameterForm:
    """Eq. 23 generalised: the solutions of A T = tau are T = offset + slope T_j, with T_j free.

    ``free`` (N,) is j, ``offset`` and ``slope`` (N, n) have offset_j = 0 and slope_j = 1.
    """

    free: np.ndarray
    offset: np.ndarray
    slope: np.ndarray

    @classmethod
    def build(cls, solutions: AffineSolutions) -> OneParameterForm:
        """From a 1-D null space n: j = argmax |n_j|, slope = n / n_j, offset = T0 - T0_j slope.

        The other thrusters then solve the square system A_{-j} T_{-j} = tau - a_j T_j, non-singular
        exactly when n_j != 0; the largest |n_j| keeps it best conditioned. For Odin with
        W = diag(1/2 1 1 1), n is proportional to (1/w_1 ... 1/w_4) and j = 1: this is Eq. 23.
        """
        null = solutions.null[..., 0]
        free = np.argmax(np.abs(null), axis=1)
        pick = free[:, None]
        slope = null / np.take_along_axis(null, pick, axis=1)
        offset = solutions.particular - np.take_along_axis(solutions.particular, pick, axis=1) * slope
        return cls(free, offset, slope)

    def thrust(self, free_thrust: np.ndarray) -> np.ndarray:
        """T (N, n) for T_j = ``free_thrust`` (N,)."""
        return self.offset + self.slope * free_thrust[:, None]


def null_dimension(effectiveness: np.ndarray) -> int:
    """dim null(B): the number of free parameters left once B T = tau holds."""
    return effectiveness.shape[1] - int(effective_rank(effectiveness))


def _groups(effectiveness: np.ndarray, weights: np.ndarray) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """(live mask, row indices) per distinct set of live thrusters *and* rank of B W among the rows.

    Rows of one group share the shape of their search; a nearly dead thruster (w = 1e-12) can lower the rank
    of one row's B W without changing its live set, so the rank splits groups too.
    """
    alive = weights > 0.0
    ranks = effective_rank(effectiveness[None] * weights[:, None, :])
    keys = np.column_stack([alive, ranks])
    patterns, which = np.unique(keys, axis=0, return_inverse=True)
    for index, pattern in enumerate(patterns):
        yield pattern[:-1].astype(bool), np.flatnonzero(which.ravel() == index)


def _first_row(batch: BatchSolution) -> Solution:
    return Solution(batch.thrust[0], str(batch.status[0]), int(batch.iterations[0]))


def _within_bounds(live: np.ndarray, iterations: np.ndarray) -> SearchResult:
    """Divide rows with ||T||_inf > 1 by their norm (``direction-preserved``); others are ``optimal``."""
    norm = np.max(np.abs(live), axis=1, initial=0.0)
    over = norm > 1.0
    live = np.where(over[:, None], live / np.where(over, norm, 1.0)[:, None], live)
    return live, np.where(over, "direction-preserved", "optimal").astype(object), iterations


class _QpsoAllocator(Allocator):
    """What both QPSO allocators share: the options, the Generator, grouping rows by live set."""

    seeded = True

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        particles: int = 30,
        iterations: int = 100,
        beta: qpso.Beta = (1.0, 0.5),
        seed: int | np.random.Generator | None = None,
        stagnation: int | None = None,
        stagnation_tol: float = 0.0,
        tolerance: float = 1e-6,
    ) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        try:
            self.search = qpso.QpsoOptions(particles, iterations, beta, stagnation, stagnation_tol)
        except ValueError as exc:
            raise OptionError(f"{type(self).__name__}: {exc}") from exc
        self._rng = np.random.default_rng(seed)

    def _minimize(
        self, fitness: Callable[[np.ndarray], np.ndarray], lower: np.ndarray, upper: np.ndarray
    ) -> qpso.QpsoBatchResult:
        return qpso.minimize_many(fitness, lower, upper, seed=self._rng, **self.search.keywords())

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        return _first_row(self._solve_many(demand[None], weights[None]))

    def _solve_many(self, demands: np.ndarray, weights: np.ndarray) -> BatchSolution:
        rows = demands.shape[0]
        thrust = np.zeros((rows, self.thrusters))
        status = np.full(rows, "rank-deficient: no thrust available", dtype=object)
        iterations = np.zeros(rows, dtype=int)
        for alive, group in _groups(self.effectiveness, weights):
            if not alive.any():
                continue
            effective = self.effectiveness[:, alive][None] * weights[group][:, None, alive]
            live, status[group], iterations[group] = self._search(effective, demands[group])
            thrust[np.ix_(group, np.flatnonzero(alive))] = live
        return BatchSolution(thrust, status, iterations)

    @abstractmethod
    def _search(self, effective: np.ndarray, demands: np.ndarray) -> SearchResult:
        """Live thrust, status and iterations for rows sharing a live set; ``effective`` is (N, k, n)."""


def _rank_note(solutions: AffineSolutions, result: SearchResult) -> SearchResult:
    live, status, iterations = result
    return live, ("rank-deficient, " + status) if solutions.rank_deficient else status, iterations


class Qpso1D(_QpsoAllocator):
    """``qpso-1d``: Eq. 23, QPSO over the one free thruster T_j of a 1-D null space; fitness Eq. 21.

    Works for any layout whose live effective matrix B W has a 1-D null space (Odin with every thruster
    alive); the free thruster is chosen per row by :class:`OneParameterForm`. Eq. 23 as printed divides by
    w_2, w_3, w_4 (and the text's condition "w_1, w_3, w_4 != 0" names the wrong weights); choosing j by the
    null vector never divides by zero. When dead thrusters leave a unique solution (Odin with one thruster
    dead: Eq. 13) there is nothing to search and that solution is returned. A layout whose B has a null
    space of another dimension raises :class:`EffectivenessError`: use ``qpso``. T_j is searched in
    [-r, r] (module docstring).
    """

    name = "qpso-1d"

    def __init__(self, effectiveness: np.ndarray | None = None, **options: object) -> None:
        super().__init__(effectiveness, **options)  # type: ignore[arg-type]
        dimension = null_dimension(self.effectiveness)
        if dimension != 1:
            raise EffectivenessError(
                f"qpso-1d (Eq. 23) needs a 1-D null space of B, this one has dimension {dimension}: "
                "use 'qpso', which searches a null space of any dimension"
            )

    def _search(self, effective: np.ndarray, demands: np.ndarray) -> SearchResult:
        solutions = AffineSolutions.build(effective, demands)
        dimension = solutions.null.shape[2]
        if dimension == 0:  # dead thrusters left a unique solution (Eq. 13): nothing to search
            return _rank_note(
                solutions, _within_bounds(solutions.particular, np.zeros(len(demands), dtype=int))
            )
        if dimension != 1:
            raise EffectivenessError(
                f"qpso-1d (Eq. 23) needs a 1-D null space of the live B W; with these weights it has "
                f"dimension {dimension} (dead thrusters?): use 'qpso' or 'hybrid'"
            )
        form = OneParameterForm.build(solutions)
        offset, slope = form.offset[:, :, None], form.slope[:, :, None]
        radius = solutions.radius[:, None]

        def fitness(free_thrust: np.ndarray) -> np.ndarray:  # Eq. 21 along Eq. 23's line
            thrust = offset + slope * free_thrust[:, None, :, 0]  # (N, n, P): fast reduction over n
            return np.max(np.abs(thrust), axis=1)

        result = self._minimize(fitness, -radius, radius)
        return _rank_note(solutions, _within_bounds(form.thrust(result.x[:, 0]), result.iterations))


class Qpso(_QpsoAllocator):
    """``qpso``: QPSO over the whole solution set, any number of thrusters (Sec. 4.2.3's "multi parameter").

    ``parametrisation="null-space"`` (default) searches z in T = T0 + N z over the box of the module
    docstring: B W T = tau holds exactly by construction, and the fitness is Eq. 21, ||T||_inf. With a 0-D
    null space the solution is unique and no search runs.

    ``parametrisation="penalty"`` is the paper's "full 4-D" reading: T itself is searched in [-1, 1]^n (the
    live thrusters) with fitness ||T||_inf + penalty ||B W T - tau||_1. It is **inexact**: the equality is
    only approached, and with the default budget the l-inf gap to the optimum is large; it is kept for
    comparison, status ``penalty``. The paper gives no weight; ``penalty`` (rho) defaults to 10.
    """

    name = "qpso"

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        parametrisation: Parametrisation = "null-space",
        penalty: float = 10.0,
        **options: object,
    ) -> None:
        super().__init__(effectiveness, **options)  # type: ignore[arg-type]
        if parametrisation not in PARAMETRISATIONS:
            raise OptionError(
                f"unknown parametrisation {parametrisation!r}; choose one of {', '.join(PARAMETRISATIONS)}"
            )
        if not (np.isfinite(penalty) and penalty > 0.0):
            raise OptionError(f"penalty must be a positive number, got {penalty!r}")
        self.parametrisation: Parametrisation = parametrisation
        self.penalty = float(penalty)

    def _search(self, effective: np.ndarray, demands: np.ndarray) -> SearchResult:
        if self.parametrisation == "penalty":
            return self._search_penalised(effective, demands)
        solutions = AffineSolutions.build(effective, demands)
        rows, _, dimension = solutions.null.shape
        if dimension == 0:
            return _rank_note(solutions, _within_bounds(solutions.particular, np.zeros(rows, dtype=int)))
        half_width = solutions.radius[:, None] * np.sum(np.abs(solutions.null), axis=1)  # r ||N_k||_1
        particular = solutions.particular[:, :, None]

        def fitness(z: np.ndarray) -> np.ndarray:  # Eq. 21 over T = T0 + N z
            thrust = particular + solutions.null @ np.swapaxes(z, 1, 2)  # (N, n, P): fast reduction over n
            return np.max(np.abs(thrust), axis=1)

        result = self._minimize(fitness, -half_width, half_width)
        live = solutions.particular + np.einsum("nmq,nq->nm", solutions.null, result.x)
        return _rank_note(solutions, _within_bounds(live, result.iterations))

    def _search_penalised(self, effective: np.ndarray, demands: np.ndarray) -> SearchResult:
        rows, _, live_count = effective.shape
        demand = demands[:, :, None]

        def fitness(thrust: np.ndarray) -> np.ndarray:  # Eq. 21 + penalty ||B W T - tau||_1
            column = np.swapaxes(thrust, 1, 2)  # (N, n, P)
            residual = effective @ column - demand
            return np.max(np.abs(column), axis=1) + self.penalty * np.sum(np.abs(residual), axis=1)

        bound = np.ones((rows, live_count))
        result = self._minimize(fitness, -bound, bound)
        return result.x, np.full(rows, "penalty", dtype=object), result.iterations


class Hybrid(Allocator):
    """``hybrid``: the paper's strategy (Fig. 6; Secs. 4.1, 4.2.1, 5.1), composed of the allocators above.

    * a dead thruster (any w_i = 0): Eq. 13's inverse of the live columns, then truncation (Sec. 4.1: "the
      T-approximation ... and optimisation algorithms cannot be applied in this case"); status
      ``inverse, <unsaturated|truncated>``.
    * otherwise (partial faults or healthy): the weighted pseudo-inverse (B W)^+ tau (``wpinv``; Eq. 17 as
      printed does not meet Eq. 16, see ``pseudo_inverse``). If every |T_i| <= 1 it is used as is, status
      ``wpinv, unsaturated`` (the paper writes -1 < T_i < 1; a thrust exactly at the bound is kept); else
      QPSO reallocates: ``qpso-1d`` when dim null(B) = 1 (Odin), else ``qpso``; status e.g.
      ``qpso-1d optimal``.

    The QPSO options (and ``seed``) are those of :class:`Qpso1D` / :class:`Qpso`.
    """

    name = "hybrid"
    seeded = True

    def __init__(
        self, effectiveness: np.ndarray | None = None, *, tolerance: float = 1e-6, **options: object
    ) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        self._inverse = PseudoInverse(self.effectiveness, base="inverse", tolerance=tolerance)
        self._wpinv = PseudoInverse(
            self.effectiveness, base="wpinv", saturation="truncate", tolerance=tolerance
        )
        search = Qpso1D if null_dimension(self.effectiveness) == 1 else Qpso
        self._qpso: _QpsoAllocator = search(self.effectiveness, tolerance=tolerance, **options)

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        return _first_row(self._solve_many(demand[None], weights[None]))

    def _solve_many(self, demands: np.ndarray, weights: np.ndarray) -> BatchSolution:
        rows = demands.shape[0]
        thrust = np.zeros((rows, self.thrusters))
        status = np.empty(rows, dtype=object)
        iterations = np.zeros(rows, dtype=int)
        dead = np.any(weights == 0.0, axis=1)
        if dead.any():  # Sec. 4.1, Eq. 13
            inverse = self._inverse.allocate_many(demands[dead], weights[dead])
            thrust[dead], status[dead] = inverse.thrust, "inverse, " + inverse.status
        partial = np.flatnonzero(~dead)
        if partial.size:  # Sec. 4.2.1
            first = self._wpinv.allocate_many(demands[partial], weights[partial])
            thrust[partial], status[partial] = first.thrust, "wpinv, " + first.status
            out = partial[[status.endswith("truncated") for status in first.status]]  # a |T_i| > 1: QPSO
            if out.size:
                second = self._qpso.allocate_many(demands[out], weights[out])
                thrust[out], iterations[out] = second.thrust, second.iterations
                status[out] = f"{self._qpso.name} " + second.status
        return BatchSolution(thrust, status, iterations)
