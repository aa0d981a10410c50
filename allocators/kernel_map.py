"""The exact minimum-utilisation map of one weight vector, derived in microseconds from the cached tables.

:func:`weighted_map` is what a ``linf`` plan holds: the layout's :class:`allocators.kernel.Structure`
(built once per effectiveness matrix and bounds, cached), the facet mask of the pattern of dead thrusters
(cached per pattern) and the facet offsets of these weights (one product). Calls go to the compiled kernel
(:mod:`allocators.kernel_numba`) where numba is installed, else to the numpy kernel; the two give the same
thrust to rounding. Where the tables do not apply, the map is :class:`allocators.exact.ExactMap` (its own
derivation in the range of B W when a DOF is lost, and a per-call LP beyond
:data:`allocators.kernel.MAX_PLANES` planes).

Every answer is finite and within [lower, upper] for every finite demand: the kernels scale the demand to a
largest entry of 1 (the map is positively homogeneous) and clip against rounding.
"""

from __future__ import annotations

import importlib.util
from collections.abc import Callable
from functools import cached_property
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from allocators import exact, kernel
from allocators.kernel import UNSAFE_CODE
from allocators.rank import alive as live_thrusters
from allocators.results import Outcome

__all__ = ["COMPILED", "UNSAFE_CODE", "ExactSolver", "TableMap", "codes", "weighted_map"]

#: Whether the compiled kernel is used (numba installed); tests switch it off to compare the paths.
COMPILED = importlib.util.find_spec("numba") is not None

if TYPE_CHECKING:
    from allocators import kernel_numba


class ExactSolver(Protocol):
    """What a ``linf`` plan asks of its map: :class:`TableMap` or :class:`allocators.exact.ExactMap`."""

    @property
    def explicit(self) -> bool: ...

    def solve(self, demand: np.ndarray) -> tuple[np.ndarray, float]: ...

    def solve_many(self, demands: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


_COMPILED: dict[int, tuple[kernel.Structure, kernel_numba.Compiled]] = {}


_NUMBA: list[Any] = []


def _numba() -> Any:
    """:mod:`allocators.kernel_numba`, imported on first use (importing numba takes about a second)."""
    if not _NUMBA:
        from allocators import kernel_numba

        _NUMBA.append(kernel_numba)
    return _NUMBA[0]


def _compiled(structure: kernel.Structure) -> kernel_numba.Compiled:
    kernel_numba = _numba()
    entry = _COMPILED.get(id(structure))
    if entry is None or entry[0] is not structure:
        entry = (structure, kernel_numba.Compiled(structure.tables, structure.support))
        if len(_COMPILED) > 64:
            _COMPILED.clear()
        _COMPILED[id(structure)] = entry
    return entry[1]


_PREFIXES: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _plan_prefix(structure: kernel.Structure, valid: np.ndarray) -> np.ndarray:
    """kernel_numba.plan_array's first part, [lower, upper, valid], kept per facet mask (the masks are
    cached by the structure, so a plan for new weights of a known pattern reuses it)."""
    entry = _PREFIXES.get(id(valid))
    if entry is None or entry[0] is not valid:
        prefix = _numba().plan_array(structure.lower, structure.upper, valid)
        prefix.setflags(write=False)
        if len(_PREFIXES) > 1024:
            _PREFIXES.clear()
        entry = _PREFIXES[id(valid)] = (valid, prefix)
    return entry[1]


class TableMap:
    """The exact map of (B, w, bounds) over the cached tables: :meth:`solve`, :meth:`solve_many` and
    :meth:`solve_codes`.

    Immutable after construction and thread-safe (no shared scratch).
    """

    explicit = True
    #: ``into(demand, out)``: the compiled kernel with this plan's arrays bound (no Python frame between):
    #: the thrust into ``out`` (m,), t* returned (NaN for a non-finite demand,
    #: :data:`allocators.kernel_numba.UNSAFE` where the thrust failed its check); None without numba.
    into: Callable[[np.ndarray, np.ndarray], float] | None = None

    def __init__(self, structure: kernel.Structure, weights: np.ndarray, valid: np.ndarray) -> None:
        self.structure = structure
        self.weights = weights  # dead thrusters 0
        self.valid = valid
        self.lower, self.upper = structure.lower, structure.upper
        self.thrusters = structure.tables.thrusters
        self._plan: np.ndarray | None = None
        self._kernel: kernel_numba.Compiled | None = None
        self._composed = None
        self._lazy: kernel.LazyMap | None = None
        self.compiled = COMPILED
        if COMPILED:
            self._kernel = _compiled(structure)
            self._plan = _numba().extended(_plan_prefix(structure, valid), structure.dense, valid, weights)
            self.into = self._kernel.bound(self._plan)
        else:  # numpy: per-facet maps, all at once where few and flat, else as demands reach them
            self._composed = kernel.composed(structure.tables, self.offsets, weights, self.lower, self.upper)
            if self._composed is None:
                self._lazy = kernel.LazyMap(structure.tables, self.offsets, weights, self.lower, self.upper)

    @cached_property
    def offsets(self) -> np.ndarray:
        """(P, 2) offsets d(+h), d(-h) of every plane (:meth:`allocators.kernel.Structure.offsets`; inf for a
        plane that is no facet). The compiled kernel's plan holds their inverses (built from the weights
        in one call), so they are derived only when asked for: by the numpy kernel and the export."""
        return self.structure.offsets(self.weights, self.valid)

    def solve(self, demand: np.ndarray) -> tuple[np.ndarray, float]:
        """(thrust (m,), t*) for one demand (k,): the lexicographic optimum, Durham-scaled beyond t* = 1."""
        if self.into is not None:
            out = np.empty(self.thrusters)
            return out, self.into(demand, out)
        if self._composed is not None:
            return kernel.evaluate_composed(*self._composed, self.lower, self.upper, demand)
        if self._lazy is not None:
            return self._lazy.solve(demand)
        t = self.structure.tables
        return kernel.evaluate(t, self.offsets, self.weights, self.lower, self.upper, demand)

    def solve_many(self, demands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(thrust (N, m), t* (N,)) for rows (N, k)."""
        x = np.asarray(demands, dtype=float)
        if self._kernel is not None and self._plan is not None:
            return self._kernel.many(self._plan, self.weights, x)
        s = self.structure
        return kernel.evaluate_many(
            s.tables, s.support, s.gather, self.valid, self.weights, self.lower, self.upper, x, self.offsets
        )

    def solve_codes(self, demands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(thrust (N, m), codes (N,) int8) for finite rows (N, k): each row's :class:`Outcome` code, or
        :data:`UNSAFE_CODE` where its thrust is not finite and within the bounds (see :func:`codes`).

        Compiled, a batch of at least as many rows as the tree has leaves goes through the plan's composed
        tree (:meth:`allocators.kernel_numba.Compiled.tree`, built on the first such batch and kept: its
        build costs about a row per leaf), others through the tables."""
        if self._kernel is not None and self._plan is not None:
            composes = self._kernel.composes and demands.shape[0] >= self._kernel.tree_size[2]
            tree = self._tree if composes else None
            if tree is not None:
                thrust, found, _ = self._kernel.tree_batch(tree, self.lower, self.upper, demands)
            else:
                thrust, found, _ = self._kernel.batch(self._plan, self.weights, demands)
            return thrust, found
        thrust, optimum = self.solve_many(demands)
        return thrust, codes(thrust, optimum, self.lower, self.upper)

    @cached_property
    def _tree(self) -> kernel_numba.Tree | None:
        """The composed tree of this plan for the compiled batch (derived on the first large batch, not
        per plan)."""
        assert self._kernel is not None and self._plan is not None
        return self._kernel.tree(self._plan)


def codes(thrust: np.ndarray, optimum: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Per row: ``DIRECTION_PRESERVED`` for t* > 1, else ``OPTIMAL``, and :data:`UNSAFE_CODE` where the
    thrust is not finite and within [lower, upper] (what the compiled kernel writes in the same pass)."""
    found = np.where(optimum > 1.0, np.int8(Outcome.DIRECTION_PRESERVED), np.int8(Outcome.OPTIMAL))
    safe = np.logical_and.reduce((thrust >= lower) & (thrust <= upper), axis=1) & (optimum >= 0.0)
    found[~safe] = UNSAFE_CODE
    return found


def weighted_map(
    effectiveness: np.ndarray,
    weights: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    alive: np.ndarray | None = None,
    structure: kernel.Structure | None = None,
) -> TableMap | exact.ExactMap:
    """The exact map of B (k x m) with weights w (m,) in [0, 1] and static bounds: a :class:`TableMap`
    where the tables apply, else :class:`allocators.exact.ExactMap` (a lost DOF, or a layout beyond
    :data:`allocators.kernel.MAX_PLANES`). ``alive``: the live mask, ``structure``: the layout's
    :func:`allocators.kernel.structure` for these bounds, if the caller has them."""
    if structure is None:
        structure = kernel.structure(effectiveness, lower, upper)
    if alive is None:
        alive = live_thrusters(effectiveness, weights)
    valid = None if structure is None or not alive.any() else structure.valid(alive)
    if structure is None or valid is None:
        return exact.ExactMap.build(effectiveness, weights, lower, upper)
    return TableMap(structure, weights if alive.all() else np.where(alive, weights, 0.0), valid)


def table_rows(
    effectiveness: np.ndarray,
    weights: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    alive: np.ndarray | None = None,
) -> np.ndarray:
    """Which rows of weights (N, m) the tables answer: those whose live thrusters keep every DOF.
    ``alive``: the rows' live masks (N, m), if the caller has them."""
    structure = kernel.structure(effectiveness, lower, upper)
    if structure is None:
        return np.zeros(weights.shape[0], dtype=bool)
    patterns, which = _patterns(live_thrusters(effectiveness, weights) if alive is None else alive)
    usable = np.array([bool(p.any()) and structure.valid(p) is not None for p in patterns], dtype=bool)
    return usable[which]


def _patterns(alive: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of a bool (N, m) mask and each row's index among them (bit codes when m <= 62:
    np.unique over rows sorts a structured view, ~40x slower)."""
    if alive.shape[1] > 62:
        patterns, which = np.unique(alive, axis=0, return_inverse=True)
        return patterns, which.ravel()
    codes = alive.astype(np.int64) @ (np.int64(1) << np.arange(alive.shape[1], dtype=np.int64))
    _, first, which = np.unique(codes, return_index=True, return_inverse=True)
    return alive[first], which.ravel()


def rows_with_own_weights(
    effectiveness: np.ndarray,
    weights: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    demands: np.ndarray,
    alive: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(thrust (N, m), codes (N,) int8) for finite rows with weights (N, m) of their own, every row one
    that :func:`table_rows` accepts; codes as :meth:`TableMap.solve_codes`. ``alive``: the rows' live
    masks (N, m), if the caller has them (as for :func:`table_rows`).

    Rows are grouped by their pattern of dead thrusters (one facet mask each); within a group every row's
    offsets are computed for the levels it visits.
    """
    structure = kernel.structure(effectiveness, lower, upper)
    if structure is None:
        raise ValueError("the layout has no tables (beyond MAX_PLANES): plan per weight vector")
    if alive is None:
        alive = live_thrusters(effectiveness, weights)
    patterns, which = _patterns(alive)
    live = np.where(alive, weights, 0.0)
    rows, m = demands.shape[0], effectiveness.shape[1]
    thrust, found = np.empty((rows, m)), np.empty(rows, dtype=np.int8)
    for index, pattern in enumerate(patterns):
        mask = structure.valid(pattern)
        if mask is None:
            raise ValueError("a row's live thrusters lose a DOF: plan per weight vector")
        part = slice(None) if len(patterns) == 1 else np.flatnonzero(which == index)
        if COMPILED:
            plan = _numba().plan_array(structure.lower, structure.upper, mask)
            thrust[part], found[part], _ = _compiled(structure).batch(
                plan, live[part], demands[part], use_offsets=False
            )
        else:
            s = structure
            values, optimum = kernel.evaluate_many(
                s.tables, s.support, s.gather, mask, live[part], s.lower, s.upper, demands[part]
            )
            thrust[part], found[part] = values, codes(values, optimum, s.lower, s.upper)
    return thrust, found
