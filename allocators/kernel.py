"""The exact map's weight- and bounds-independent structure as flat tables, and the numpy kernel over them.

:mod:`allocators.exact` derives the minimum-utilisation map of one (B, w, bounds): the attainable
zonotope A [lower, upper] (A = B diag(w)) has facets g_f . tau <= 1 with g_f = h_f / d_f, and on facet f
the thrusters outside its plane sit at t* times a bound while the in-plane ones solve a smaller problem of
the same kind (a nested map when the plane holds more than k - 1 columns). What of that depends on w and
the bounds is small:

* the planes, their unit normals h and in-plane sets P(h) are spanned by columns of B, and a positive
  weight scales a column without turning it: they depend on B alone (the same holds at every nesting
  level, whose layouts are Q^T B_P diag(w_P) with Q an orthonormal basis of the plane);
* the sign of h . a_i = w_i h . b_i, hence which bound an out-of-plane thruster takes, depends on B alone;
* the offset d(h) = sum_i w_i max(h . b_i upper_i, h . b_i lower_i) is linear in w (Eq. 21's gauge);
* the in-plane solve of a non-degenerate facet is A_P^+ = diag(1/w_P) B_P^+ (B_P of full column rank).

So :func:`flat_tables` builds the structure of B once, and a plan for new weights only computes the
offsets (one product, :meth:`Structure.offsets`); :func:`evaluate` descends the levels for one demand.

Dead thrusters (w_i = 0 by :func:`allocators.rank.alive`)
    The facets of the zonotope of the live columns are among the planes of B: those whose live in-plane
    columns still span r - 1 dimensions (r the level's dimension). :meth:`Structure.valid` marks them
    (a rank test, per pattern of dead thrusters); the others get an infinite offset and are never chosen.
    When the live columns of B lose rank (a DOF is lost) the tables do not apply; :meth:`Structure.rank`
    says so and callers use :class:`allocators.exact.ExactMap`, which works in the range.

The flat tables (:class:`FlatTables`) are plain arrays with integer links, the form a compiled kernel
(:mod:`allocators.kernel_numba`) or a C code generator consumes: levels point at their rows of the plane
and column arrays, planes point at the level of their in-plane sub-problem.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from allocators import exact
from allocators.rank import rank_of_singular_values

__all__ = [
    "MAX_PLANES",
    "UNSAFE_CODE",
    "FlatTables",
    "Structure",
    "evaluate",
    "evaluate_many",
    "flat_tables",
    "structure",
]

#: Planes (all nesting levels) at most in one layout's tables: C(24, 5) = 42,504 planes of a generic 6 x 24
#: layout fit; beyond, callers solve each demand by LP.
MAX_PLANES = 100_000
#: Column subsets enumerated at most per level (batched SVDs of r x (r-1) matrices).
MAX_SUBSETS = 200_000
#: Structures kept (one per distinct effectiveness matrix, least recently used first out).
STRUCTURE_CACHE = 16
#: The row code of a thrust that failed the safety net's check (not finite, or outside its bounds), beside
#: the :class:`allocators.results.Outcome` codes in a batch's codes (the compiled kernel writes it too).
UNSAFE_CODE = -1


class TooLarge(Exception):
    """The layout's tables would exceed MAX_PLANES or MAX_SUBSETS (callers solve by LP instead)."""


@dataclass(frozen=True)
class FlatTables:
    """The structure of the exact map of one effectiveness matrix B (k x m), as flat read-only arrays.

    Level 0 is the layout itself (dimension k, every thruster with a nonzero column); every degenerate
    plane links to the level of its in-plane sub-problem (dimension r - 1, its in-plane columns). Arrays
    are padded to k (vector entries) and m (column entries); only the first r, resp. n, entries of a level
    of dimension r with n columns are meaningful.

    Attributes
    ----------
    dofs, thrusters : int
        k and m.
    level_dim : (L,) int64
        r, the dimension of each level.
    level_planes : (L, 2) int64
        [first, end) rows of the plane arrays that belong to each level.
    level_columns : (L, 2) int64
        [first, end) entries of ``columns`` and ``vectors`` that belong to each level.
    columns : (C,) int64
        The thruster (0..m-1) of each level column.
    vectors : (C, k) float64
        That thruster's column of B in its level's coordinates (level 0: b_i itself).
    normal : (P, k) float64
        Unit normal h of each plane, in its level's coordinates.
    projection : (P, m) float64
        h . v_j for the level's columns j (local order); exactly 0 for in-plane columns.
    in_plane : (P, m) bool
        Whether the level's column j lies in the plane (local order).
    child : (P,) int64
        -1 when the plane holds exactly r - 1 columns (the in-plane solve is unique), else the level of the
        in-plane sub-problem.
    solve : (P, k, k) float64
        Rows 0..r-2, columns 0..r-1: for child -1 the pseudo-inverse of the in-plane vectors (its rows in
        the in-plane columns' local order), else Q^T, the sub-level's coordinates of a vector in the plane.
    """

    dofs: int
    thrusters: int
    level_dim: np.ndarray
    level_planes: np.ndarray
    level_columns: np.ndarray
    columns: np.ndarray
    vectors: np.ndarray
    normal: np.ndarray
    projection: np.ndarray
    in_plane: np.ndarray
    child: np.ndarray
    solve: np.ndarray

    @property
    def planes(self) -> int:
        """P, the number of planes over all levels (each gives the two facets +h and -h)."""
        return int(self.normal.shape[0])

    @property
    def levels(self) -> int:
        """L, the number of levels (1 + the number of degenerate planes)."""
        return int(self.level_dim.shape[0])


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array


@dataclass
class _Builder:
    k: int
    m: int
    dims: list[int] = field(default_factory=list)
    plane_ranges: list[tuple[int, int]] = field(default_factory=list)
    column_ranges: list[tuple[int, int]] = field(default_factory=list)
    columns: list[np.ndarray] = field(default_factory=list)
    vectors: list[np.ndarray] = field(default_factory=list)
    planes: list[tuple[np.ndarray, ...]] = field(default_factory=list)  # per level: its plane arrays
    count: int = 0

    def level(self, vectors: np.ndarray, columns: np.ndarray) -> int:
        """Add the level of ``vectors`` (r x n, rank r, nonzero columns) for thrusters ``columns``."""
        r, n = vectors.shape
        index = len(self.dims)
        self.dims.append(r)
        self.plane_ranges.append((0, 0))
        start = sum(c.size for c in self.columns)
        self.column_ranges.append((start, start + n))
        self.columns.append(columns)
        padded = np.zeros((n, self.k))
        padded[:, :r] = vectors.T
        self.vectors.append(padded)
        if r == 1:
            normals, masks, bases = np.ones((1, 1)), np.zeros((1, n), dtype=bool), np.zeros((1, 1, 0))
        else:
            if math.comb(n, r - 1) > MAX_SUBSETS:
                raise TooLarge
            normals, masks, bases = exact.spanned_planes(vectors)
        count = normals.shape[0]
        self.count += count
        if self.count > MAX_PLANES:
            raise TooLarge
        projection = np.where(masks, 0.0, normals @ vectors)
        solve = np.zeros((count, r - 1, r))
        child = np.full(count, -1, dtype=np.int64)
        unique = masks.sum(axis=1) == r - 1
        if r > 1 and unique.any():  # one batched pseudo-inverse of the in-plane vectors
            spans = np.nonzero(masks[unique])[1].reshape(-1, r - 1)
            solve[unique] = np.linalg.pinv(np.transpose(vectors[:, spans], (1, 0, 2)))
        for row in np.flatnonzero(~unique):
            inside = np.flatnonzero(masks[row])
            solve[row] = bases[row].T
            child[row] = self.level(bases[row].T @ vectors[:, inside], columns[inside])
        first = sum(block[0].shape[0] for block in self.planes)
        self.planes.append((normals, masks, projection, child, solve))
        self.plane_ranges[index] = (first, first + count)
        return index

    def tables(self) -> FlatTables:
        k, m = self.k, self.m
        count = sum(block[0].shape[0] for block in self.planes)
        normal, projection = np.zeros((count, k)), np.zeros((count, m))
        in_plane, child = np.zeros((count, m), dtype=bool), np.empty(count, dtype=np.int64)
        solve = np.zeros((count, k, k))
        first = 0
        for normals, masks, proj, links, matrices in self.planes:
            rows = slice(first, first + normals.shape[0])
            r, n = normals.shape[1], masks.shape[1]
            normal[rows, :r], in_plane[rows, :n], projection[rows, :n] = normals, masks, proj
            child[rows], solve[rows, : r - 1, :r] = links, matrices
            first += normals.shape[0]
        return FlatTables(
            dofs=k,
            thrusters=m,
            level_dim=_frozen(np.array(self.dims, dtype=np.int64)),
            level_planes=_frozen(np.array(self.plane_ranges, dtype=np.int64).reshape(-1, 2)),
            level_columns=_frozen(np.array(self.column_ranges, dtype=np.int64).reshape(-1, 2)),
            columns=_frozen(np.concatenate(self.columns).astype(np.int64)),
            vectors=_frozen(np.concatenate(self.vectors)),
            normal=_frozen(normal),
            projection=_frozen(projection),
            in_plane=_frozen(in_plane),
            child=_frozen(child),
            solve=_frozen(solve),
        )


def flat_tables(effectiveness: np.ndarray) -> FlatTables:
    """The weight- and bounds-independent structure of the exact map of B (k x m) as :class:`FlatTables`.

    Level 0 holds the thrusters whose column of B is nonzero; their columns must span all k DOFs.

    Parameters
    ----------
    effectiveness : (k, m) array of full row rank

    Returns
    -------
    FlatTables

    Raises
    ------
    allocators.exact.LayoutError
        When B is not finite or its columns do not span k dimensions.
    TooLarge
        When the tables would hold more than :data:`MAX_PLANES` planes.
    """
    b, _ = exact._layout(effectiveness, None)
    k, m = b.shape
    nonzero = np.flatnonzero(np.linalg.norm(b, axis=0) > 0.0)
    if int(rank_of_singular_values(np.linalg.svd(b[:, nonzero], compute_uv=False))) < k:
        raise exact.LayoutError(f"the columns of the effectiveness matrix do not span its {k} rows")
    builder = _Builder(k, m)
    builder.level(b[:, nonzero], nonzero)
    return builder.tables()


class Structure:
    """:class:`FlatTables` of one B with what a plan derives from them for given bounds and weights.

    Thread-safe; the per-pattern validity masks are cached. Build with :func:`structure`.
    """

    def __init__(self, tables: FlatTables, lower: np.ndarray, upper: np.ndarray) -> None:
        self.tables = tables
        self.lower, self.upper = _frozen(np.array(lower, dtype=float)), _frozen(np.array(upper, dtype=float))
        t = tables
        p = t.planes
        plane_level = np.empty(p, dtype=np.int64)
        for level, (p0, p1) in enumerate(t.level_planes):
            plane_level[p0:p1] = level
        # per plane, the thruster of each local column (m for padding, whose weight is 0)
        gather = np.full((p, t.thrusters), t.thrusters, dtype=np.int64)
        for level, (c0, c1) in enumerate(t.level_columns):
            rows = plane_level == level
            gather[rows, : c1 - c0] = t.columns[c0:c1]
        padded_lower, padded_upper = np.r_[self.lower, -1.0], np.r_[self.upper, 1.0]
        low, high = padded_lower[gather], padded_upper[gather]
        proj = t.projection
        support = np.empty((p, 2, t.thrusters))  # d(+h) and d(-h) per unit weight of each local column
        support[:, 0] = np.maximum(proj * high, proj * low)
        support[:, 1] = np.maximum(-proj * high, -proj * low)
        self.support = _frozen(support)
        self.gather = _frozen(gather)
        # the same supports against global thruster indices, side-major (d(+h) of every plane, then
        # d(-h)): d = dense @ w, one product per plan
        dense = np.zeros((2, p, t.thrusters + 1))
        index = (np.arange(2)[:, None, None], np.arange(p)[None, :, None], gather[None, :, :])
        np.add.at(dense, index, np.transpose(support, (1, 0, 2)))
        self.dense = _frozen(dense[:, :, : t.thrusters].reshape(2 * p, t.thrusters))
        self.plane_level = _frozen(plane_level)
        #: The facet mask of a healthy pattern (every plane a facet), one shared array.
        self.every = _frozen(np.ones(p, dtype=bool))
        self._valid: OrderedDict[bytes, np.ndarray | None] = OrderedDict()
        self._lock = threading.Lock()

    def offsets(self, weights: np.ndarray, valid: np.ndarray) -> np.ndarray:
        """(P, 2) offsets d(+h), d(-h) for the weights (m,) (dead thrusters 0); inf for invalid planes.

        A view of one side-major (2P,) product (:attr:`dense`), d(+h) of every plane then d(-h)."""
        d = (self.dense @ weights).reshape(2, -1).T
        if valid is not self.every and not valid.all():
            d[~valid] = np.inf
        return d

    def valid(self, alive: np.ndarray) -> np.ndarray | None:
        """Which planes are facets of the live zonotope for the live mask (m,), or None if rank is lost.

        A plane of a level of dimension r is a facet when its live in-plane columns span r - 1 dimensions
        (module docstring). Cached per mask.
        """
        key = np.asarray(alive, dtype=bool).tobytes()
        with self._lock:
            if key in self._valid:
                self._valid.move_to_end(key)
                return self._valid[key]
        mask = self._compute_valid(np.asarray(alive, dtype=bool))
        with self._lock:
            self._valid[key] = mask
            if len(self._valid) > 256:
                self._valid.popitem(last=False)
        return mask

    def _compute_valid(self, alive: np.ndarray) -> np.ndarray | None:
        t = self.tables
        c0, c1 = t.level_columns[0]
        top = t.vectors[c0:c1][alive[t.columns[c0:c1]]]
        if top.shape[0] == 0 or int(rank_of_singular_values(np.linalg.svd(top, compute_uv=False))) < t.dofs:
            return None
        if alive.all():
            return self.every
        live_local = np.r_[alive, False][self.gather] & t.in_plane  # (P, m)
        valid = np.ones(t.planes, dtype=bool)
        dims = t.level_dim[self.plane_level]
        for level, (first, end) in enumerate(t.level_columns):
            rows = np.flatnonzero(self.plane_level == level)
            if rows.size == 0:
                continue
            r = int(t.level_dim[level])
            if r == 1:
                continue  # 1-D levels: the plane is {0}, always a facet of a live level
            v = t.vectors[first:end, :r]  # (n, r)
            stacked = live_local[rows][:, : end - first, None] * v[None]  # (rows, n, r)
            sigma = np.linalg.svd(stacked, compute_uv=False)
            valid[rows] = rank_of_singular_values(sigma) == dims[rows] - 1
        return _frozen(valid)


_TABLES: OrderedDict[bytes, FlatTables | None] = OrderedDict()
_STRUCTURES: OrderedDict[bytes, Structure] = OrderedDict()
_CACHE_LOCK = threading.Lock()


def _cached_tables(b: np.ndarray) -> FlatTables | None:
    key = b.tobytes() + str(b.shape).encode()
    with _CACHE_LOCK:
        if key in _TABLES:
            _TABLES.move_to_end(key)
            return _TABLES[key]
    try:
        tables: FlatTables | None = flat_tables(b)
    except (TooLarge, exact.LayoutError):  # too many planes, or B itself short of rank: ExactMap's cases
        tables = None
    with _CACHE_LOCK:
        _TABLES[key] = tables
        if len(_TABLES) > STRUCTURE_CACHE:
            _TABLES.popitem(last=False)
    return tables


def structure(effectiveness: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> Structure | None:
    """The :class:`Structure` of B with these static bounds (cached, as are the tables per B); None when
    the tables would exceed :data:`MAX_PLANES` or the columns of B do not span its rows."""
    b = np.ascontiguousarray(effectiveness, dtype=float)
    low, high = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    key = b.tobytes() + str(b.shape).encode() + low.tobytes() + high.tobytes()
    with _CACHE_LOCK:
        known = _STRUCTURES.get(key)
        if known is not None:
            _STRUCTURES.move_to_end(key)
            return known
    tables = _cached_tables(b)
    if tables is None:
        return None
    built = Structure(tables, low, high)
    with _CACHE_LOCK:
        built = _STRUCTURES.setdefault(key, built)
        if len(_STRUCTURES) > STRUCTURE_CACHE:
            _STRUCTURES.popitem(last=False)
    return built


# --------------------------------------------------------------------------------------------- kernel


def evaluate(
    tables: FlatTables,
    offsets: np.ndarray,
    weights: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    demand: np.ndarray,
) -> tuple[np.ndarray, float]:
    """(thrust (m,), t*) for one demand: the lexicographic minimum-utilisation thrust, Durham-scaled beyond 1.

    The reference descent of the tables, step for step what the compiled kernel (and a kernel generated
    in C from the same tables) does. Plans on the numpy path answer through :class:`LazyMap` or
    :func:`composed`, the same maps composed once per facet; tests/test_kernel.py checks all of them equal.

    ``offsets`` (P, 2) from :meth:`Structure.offsets` for the same ``weights`` (m,), dead thrusters 0.
    The demand is scaled to a largest entry of 1 first (the map is positively homogeneous), so any finite
    demand is safe; the thrust is clipped to [lower, upper] against rounding.
    """
    thrust = np.zeros(tables.thrusters)
    peak = float(np.max(np.abs(demand)))
    if peak == 0.0:
        return thrust, 0.0
    x = demand / peak
    level = 0
    t_top = 0.0
    while True:
        r = int(tables.level_dim[level])
        p0, p1 = tables.level_planes[level]
        c0, c1 = tables.level_columns[level]
        columns = tables.columns[c0:c1]
        s = tables.normal[p0:p1, :r] @ x
        scores = np.stack([s, -s], axis=1) / offsets[p0:p1]
        j = int(np.argmax(scores))
        p, sign = p0 + j // 2, 1.0 - 2.0 * (j % 2)
        t = float(scores.flat[j])
        if level == 0:
            t_top = t
        n = c1 - c0
        inside = tables.in_plane[p, :n]
        w = weights[columns]
        bound = np.where(sign * tables.projection[p, :n] > 0.0, upper[columns], lower[columns])
        out = ~inside
        values = np.where(w > 0.0, t * bound, 0.0)
        thrust[columns[out]] = values[out]
        residual = x - tables.vectors[c0:c1, :r][out].T @ (w[out] * values[out])
        link = int(tables.child[p])
        if link < 0:
            if r > 1:
                thrust[columns[inside]] = (tables.solve[p, : r - 1, :r] @ residual) / w[inside]
            break
        x = tables.solve[p, : r - 1, :r] @ residual
        level = link
    optimum = peak * t_top
    thrust *= peak if optimum <= 1.0 else 1.0 / t_top
    np.clip(thrust, lower, upper, out=thrust)
    return thrust, optimum


#: :func:`composed` builds the per-facet maps of level 0 only up to this many entries (facets x m x k).
COMPOSED_ENTRIES = 100_000


def composed(
    tables: FlatTables, offsets: np.ndarray, weights: np.ndarray, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """(g (2P, k), M (2P, m, k)): the scaled normals and thrust maps of level 0's facets, when none of its
    planes is degenerate and the maps are small (``COMPOSED_ENTRIES``), else None.

    On facet f the thrust is T = M_f tau (module docstring: out-of-plane thrusters at t* times their
    bound, t* = g_f . tau; in-plane ones diag(1/w_P) B_P^+ (tau - c_f t*), c_f the out-of-plane columns'
    sum), so the numpy single call is one product, an argmax and one more product, as the composed maps
    of :class:`allocators.exact.ExactMap` but derived from the tables in one vectorised pass.
    """
    k, m = tables.dofs, tables.thrusters
    p0, p1 = (int(v) for v in tables.level_planes[0])
    c0, c1 = (int(v) for v in tables.level_columns[0])
    n, count = c1 - c0, 2 * (p1 - p0)
    if np.any(tables.child[p0:p1] >= 0) or count * m * k > COMPOSED_ENTRIES:
        return None
    columns = tables.columns[c0:c1]
    w = weights[columns]
    signs = np.array([1.0, -1.0])
    normal = (tables.normal[p0:p1, None, :] * signs[None, :, None]).reshape(count, k)
    d = offsets[p0:p1].reshape(count)
    g = normal / d[:, None]  # planes that are no facet of the live zonotope (d = inf) score 0: never win
    projection = (tables.projection[p0:p1, None, :n] * signs[None, :, None]).reshape(count, n)
    inside = np.repeat(tables.in_plane[p0:p1, :n], 2, axis=0)
    bound = np.where(projection > 0.0, upper[columns], lower[columns]) * (w > 0.0) * ~inside  # (F, n)
    maps = np.zeros((count, m, k))
    maps[:, columns, :] = bound[:, :, None] * g[:, None, :]
    c = (bound * w) @ tables.vectors[c0:c1]  # (F, k): sum of out-of-plane columns at their bounds
    residual = np.eye(k)[None] - c[:, :, None] * g[:, None, :]  # (F, k, k): tau -> the in-plane demand
    solve = np.repeat(tables.solve[p0:p1, : k - 1, :k], 2, axis=0)  # (F, k-1, k)
    in_plane = solve @ residual  # (F, k-1, k), rows in the in-plane columns' order
    rows = np.nonzero(inside)
    order = np.cumsum(inside, axis=1)[rows] - 1
    with np.errstate(divide="ignore", invalid="ignore"):  # dead in-plane columns: only in planes that lose
        maps[rows[0], columns[rows[1]], :] = in_plane[rows[0], order, :] / w[rows[1], None]
    maps[~np.isfinite(d)] = 0.0
    return _frozen(g), _frozen(maps)


def evaluate_composed(
    g: np.ndarray, maps: np.ndarray, lower: np.ndarray, upper: np.ndarray, demand: np.ndarray
) -> tuple[np.ndarray, float]:
    """:func:`evaluate` over the maps of :func:`composed`: the same answer in four numpy operations."""
    peak = float(np.max(np.abs(demand)))
    if peak == 0.0:
        return np.zeros(maps.shape[1]), 0.0
    x = demand / peak
    scores = g.dot(x)
    f = scores.argmax()
    t = float(scores[f])
    thrust = maps[f].dot(x)
    optimum = peak * t
    thrust *= peak if optimum <= 1.0 else 1.0 / t
    np.minimum(thrust, upper, out=thrust)
    np.maximum(thrust, lower, out=thrust)
    return thrust, optimum


class _LazyNode(NamedTuple):
    level: int
    linear: np.ndarray  # (r, k): tau -> this level's demand
    base: np.ndarray  # (m, k): the thrust of the columns fixed above, as a map of tau
    scores: np.ndarray  # (2 Pl, k): the level's facet scores as rows acting on tau
    children: dict[int, tuple[str, Any]]  # facet -> ("leaf", (m, k) map) or ("node", _LazyNode)


class LazyMap:
    """The numpy single-call path for layouts with nested levels: the composed per-facet maps of
    :class:`allocators.exact.ExactMap`, built only for the facets (and sub-facets) a demand reaches and
    kept, so a call costs one product and an argmax per level once its path has been seen.

    A node is a level reached from tau by the linear map L (r x k) with the thrust of the columns fixed
    above it as the map B0 (m x k); its scores are (±h / d) L, and facet j's thrust (module docstring) is
    linear in tau too. Thread-safe: a facet built twice by two threads is built the same.
    """

    def __init__(
        self,
        tables: FlatTables,
        offsets: np.ndarray,
        weights: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> None:
        self.tables, self.offsets, self.weights, self.lower, self.upper = (
            tables,
            offsets,
            weights,
            lower,
            upper,
        )
        k = tables.dofs
        self.root = self._node(0, np.eye(k), np.zeros((tables.thrusters, k)))

    def _node(self, level: int, linear: np.ndarray, base: np.ndarray) -> _LazyNode:
        t = self.tables
        r = int(t.level_dim[level])
        p0, p1 = (int(v) for v in t.level_planes[level])
        normal = np.stack([t.normal[p0:p1, :r], -t.normal[p0:p1, :r]], axis=1) / self.offsets[p0:p1, :, None]
        scores = normal.reshape(-1, r) @ linear  # (2 Pl, k) acting on tau; planes with d = inf score 0
        return _LazyNode(level, linear, base, scores, {})

    def solve(self, demand: np.ndarray) -> tuple[np.ndarray, float]:
        """(thrust, t*) as :func:`evaluate`."""
        peak = float(np.max(np.abs(demand)))
        if peak == 0.0:
            return np.zeros(self.tables.thrusters), 0.0
        x = demand / peak
        node = self.root
        top = None
        while True:
            values = node.scores.dot(x)
            j = int(values.argmax())
            if top is None:
                top = float(values[j])
            child = node.children.get(j)
            if child is None:
                child = node.children[j] = self._facet(node, j)
            if child[0] == "leaf":
                thrust = child[1].dot(x)
                break
            node = child[1]
        optimum = peak * top
        thrust *= peak if optimum <= 1.0 else 1.0 / top
        np.minimum(thrust, self.upper, out=thrust)
        np.maximum(thrust, self.lower, out=thrust)
        return thrust, optimum

    def _facet(self, node: _LazyNode, j: int) -> tuple[str, Any]:
        """The leaf map or the child node of facet j of ``node``."""
        level, linear, base, scores = node.level, node.linear, node.base, node.scores
        t = self.tables
        r = int(t.level_dim[level])
        p0 = int(t.level_planes[level, 0])
        c0, c1 = (int(v) for v in t.level_columns[level])
        n, p, sign = c1 - c0, p0 + j // 2, 1.0 - 2.0 * (j % 2)
        columns = t.columns[c0:c1]
        w = self.weights[columns]
        inside = t.in_plane[p, :n]
        bound = np.where(sign * t.projection[p, :n] > 0.0, self.upper[columns], self.lower[columns])
        bound = bound * (w > 0.0) * ~inside
        score = scores[j]  # t* on this facet as a row acting on tau
        full = base.copy()
        full[columns] += bound[:, None] * score[None, :]
        c = (bound * w) @ t.vectors[c0:c1, :r]
        residual = linear - c[:, None] * score[None, :]  # (r, k): tau -> the in-plane demand
        link = int(t.child[p])
        if link < 0:
            if r > 1:
                full[columns[inside]] += (t.solve[p, : r - 1, :r] @ residual) / w[inside, None]
            return ("leaf", full)
        return ("node", self._node(link, t.solve[p, : r - 1, :r] @ residual, full))


def evaluate_many(
    tables: FlatTables,
    support: np.ndarray,
    gather: np.ndarray,
    valid: np.ndarray,
    weights: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    demands: np.ndarray,
    offsets: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(thrust (N, m), t* (N,)) for rows (N, k) with weights (N, m) of their own (or one (m,) vector).

    Vectorised over the rows: at each level the rows are grouped by the facet they choose. The offsets of
    each level are computed for each row's weights (``support`` and ``gather`` from :class:`Structure`),
    unless ``offsets`` (P, 2) of one shared weight vector are given. ``valid`` (P,) is the facet mask of
    the rows' pattern of dead thrusters (one pattern for all rows).
    """
    x = np.asarray(demands, dtype=float)
    rows = x.shape[0]
    w = np.broadcast_to(weights, (rows, tables.thrusters))
    thrust = np.zeros((rows, tables.thrusters))
    peak = np.max(np.abs(x), axis=1) if rows else np.zeros(0)
    scale = np.where(peak > 0.0, peak, 1.0)
    top = np.zeros(rows)
    _descend(tables, support, gather, valid, offsets, w, lower, upper, x / scale[:, None],
             np.arange(rows), 0, thrust, top)  # fmt: skip
    optimum = scale * top
    factor = np.where(optimum <= 1.0, scale, 1.0 / np.where(top > 0.0, top, 1.0))
    thrust *= factor[:, None]
    np.clip(thrust, lower, upper, out=thrust)
    return thrust, np.where(peak > 0.0, optimum, 0.0)


def _descend(
    tables: FlatTables,
    support: np.ndarray,
    gather: np.ndarray,
    valid: np.ndarray,
    offsets: np.ndarray | None,
    weights: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    x: np.ndarray,
    rows: np.ndarray,
    level: int,
    thrust: np.ndarray,
    top: np.ndarray,
) -> None:
    """Fill ``thrust[rows]`` for the level's columns from the sub-demands x (n, r) of that level."""
    r = int(tables.level_dim[level])
    p0, p1 = (int(v) for v in tables.level_planes[level])
    c0, c1 = (int(v) for v in tables.level_columns[level])
    n = c1 - c0
    columns = tables.columns[c0:c1]
    w = weights[rows][:, columns]  # (N, n)
    s = x @ tables.normal[p0:p1, :r].T  # (N, Pl)
    if offsets is None:
        d = np.einsum("psj,nj->nps", support[p0:p1, :, :n], w)
        d[:, ~valid[p0:p1]] = np.inf
    else:
        d = offsets[p0:p1][None]
    scores = np.stack([s, -s], axis=2) / d  # (N, Pl, 2)
    flat = scores.reshape(rows.size, -1)
    choice = flat.argmax(axis=1)
    t = flat[np.arange(rows.size), choice]
    if level == 0:
        top[rows] = t
    order = np.argsort(choice, kind="stable")
    counts = np.bincount(choice, minlength=flat.shape[1])
    ends = np.cumsum(counts)
    vectors = tables.vectors[c0:c1, :r]
    for j in np.flatnonzero(counts):
        part = order[ends[j] - counts[j] : ends[j]]
        p, sign = p0 + j // 2, 1.0 - 2.0 * (j % 2)
        inside = tables.in_plane[p, :n]
        out = ~inside
        bound = np.where(sign * tables.projection[p, :n] > 0.0, upper[columns], lower[columns])
        wp = w[part]
        values = np.where(wp > 0.0, t[part, None] * bound, 0.0)  # (n_part, n)
        target = rows[part]
        thrust[target[:, None], columns[out]] = values[:, out]
        residual = x[part] - (wp[:, out] * values[:, out]) @ vectors[out]
        link = int(tables.child[p])
        if link < 0:
            if r > 1:
                solved = residual @ tables.solve[p, : r - 1, :r].T / wp[:, inside]
                thrust[target[:, None], columns[inside]] = solved
            continue
        sub = residual @ tables.solve[p, : r - 1, :r].T
        _descend(tables, support, gather, valid, offsets, weights, lower, upper, sub, target, link,
                 thrust, top)  # fmt: skip
