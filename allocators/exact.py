"""Exact minimum-utilisation allocation as an explicit piecewise-linear map: the attainable zonotope's facets.

This is the project's generalisation of the paper's closed form (Eqs. 21-23, the QPSO problem solved
exactly) to any layout, asymmetric bounds and degenerate geometry. For an effectiveness A (k x n, full row
rank, nonzero columns a_i) and per-thruster bounds lower_i < 0 < upper_i,

    t*(tau) = min_T u(T)  s.t.  A T = tau,      u(T) = max_i max(T_i / upper_i, T_i / lower_i).

u(T) <= t exactly when T lies in t [lower, upper], so t* is the gauge (Minkowski functional) of the
zonotope Z = A [lower, upper] = {A T : lower <= T <= upper}, which holds 0 in its interior. With the
symmetric bounds [-1, 1] this is min ||T||_inf, the paper's problem.

Facets
    Every facet of a zonotope is spanned by k - 1 of its generators. Each (k-1)-subset S of columns of
    rank k - 1 spans a hyperplane with unit normal h, giving the two facets +h and -h. The support is
    d(h) = sum_i max(h.a_i upper_i, h.a_i lower_i) > 0, the facet inequality h.x <= d(h), the scaled normal
    g = h / d(h), and

        t*(tau) = max_f g_f . tau.

    Many subsets span the same plane; the plane is identified by the set P(h) = {i : |h.a_i| <= PLANE_TOL
    ||a_i||} of the columns lying in it (relative tolerance ``PLANE_TOL`` = 1e-9), and h is recomputed from
    all of A_P (its least left singular vector). There are at most 2 C(n, k-1) facets: 12 for Odin's
    3 x 4, 112 for a generic 6 x 8, 24 for the BlueROV2 Heavy (ArduSub's vectored-6DOF mixing) and for
    ``plant.layouts.vectored_eight``, whose planes are all degenerate (each holds 6 of the 8 columns).

Thrust on a facet's cone (the demands whose argmax is f)
    Thrusters outside P(h_f) sit at their bound scaled by t*: T_i = t* upper_i if g_f.a_i > 0 else
    t* lower_i (every optimum has them there: h.A T = t* d forces each term of d to its maximum). The
    in-plane thrusters solve A_P T_P = r = tau - sum_{i not in P} a_i T_i, where r lies in the plane.

    * Non-degenerate facet, |P| = k - 1: T_P = A_P^+ r is unique, and as t* = g_f.tau is linear on the
      cone, T = M_f tau with a precomputed n x k matrix M_f.
    * Degenerate facet, |P| > k - 1 (repeated or parallel thrusters, or more than k - 1 columns in one
      plane, as the BlueROV2 Heavy's horizontal and vertical quartets each span only 3 of the 6 DOFs):
      T_P is not unique. We take the minimum-utilisation T_P of the
      sub-problem  min u(T_P)  s.t.  Q^T A_P T_P = Q^T r,  with Q (k x (k-1)) an orthonormal basis of the
      plane and the same bounds: the same construction one dimension down (a nested map; it ends at
      1-D layouts, whose two facets are never degenerate). Its optimum is <= t*, so the bounds hold.
      At build time the nesting is composed into maps of tau itself (sub-facet scores g' L_f tau and
      whole-thrust maps per leaf), so a call costs one small product and argmax per level.

    The answer is therefore the lexicographic minimax optimum: first the largest utilisation t* is
    minimised, then the largest utilisation of the thrusters the face leaves free, and so on down the
    nesting. This holds for demands inside a cone; on the boundary between two cones (a set of measure
    zero) the argmax picks one of them and the thrust is still t*-optimal, though not necessarily
    lexicographically.

Outside the attainable set (t* > 1)
    T* / t* is returned (direction preserving): A T = tau / t*, the largest attainable multiple of tau
    (Durham's direct allocation), since the box t* [lower, upper] scales with t*.

Faults and rank
    The public entry points take any B (k x m) and weights w in [0, 1]. Thruster i is dead by the
    project's one rule, :func:`allocators.rank.alive` (w_i = 0, or its column of B diag(w) below
    ``DEAD_TOL`` times the largest); it gets T_i = 0. If the live
    A = B diag(w) has rank r < k, everything is done in the r-dim range: U_r^T A (r x n_live) and the
    projected demand U_r^T tau; the unreachable part of tau is not delivered (``rank_deficient``). With
    rank 0 the thrust is zero.

Limit
    The map is not built when the layout would have more than ``MAX_FACETS`` facets (or when more than
    ``MAX_SUBSETS`` column subsets would have to be enumerated, or the composed nested maps would have
    more than ``MAX_FACETS`` leaves): ``explicit`` is False and each call is solved by the LP
    :func:`linf_lp` instead (t*-optimal, without the lexicographic tie-break).

Where this map is used
    ``linf`` plans (and the safety net's exact answer) do not compose these maps per weight vector: they
    evaluate the same construction over tables built once per B (:mod:`allocators.kernel`, whose
    structure does not depend on the weights or the bounds) and come here only when the live thrusters
    lose a DOF or the tables would exceed :data:`allocators.kernel.MAX_PLANES`. :class:`ExactMap` stays
    the reference that those tables are tested against, and :func:`attainable` builds on it.

Rounding and range
    A demand is scaled to a largest entry of 1 before the map is applied (the map is positively
    homogeneous), so any finite demand is safe, and the thrust is clipped to [lower, upper] (rounding
    could leave them by an ulp). Agreement with an independent LP is
    tested to 1e-9 on t*, A T and u(T) (tests/test_exact.py).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from allocators.errors import AllocationInputError, BoundsError
from allocators.rank import alive as live_thrusters
from allocators.rank import rank_of_singular_values
from allocators.validation import check_bounds

__all__ = [
    "MAX_FACETS",
    "Attainable",
    "BoundsError",
    "ExactMap",
    "Facets",
    "LayoutError",
    "LpResult",
    "attainable",
    "direction_preserving",
    "linf_lp",
    "spanned_planes",
    "utilisation",
]

#: Relative tolerance of "column a_i lies in the plane with unit normal h": |h.a_i| <= PLANE_TOL ||a_i||.
PLANE_TOL = 1e-9
#: A demand leaves range(B W) when its distance to the range exceeds RANGE_TOL ||tau||.
RANGE_TOL = 1e-9
#: More facets than this and the explicit map is not built. The hot path costs one (F x k) product and
#: an argmax, and M holds F n k doubles: 20000 facets of a 16-thruster 6-DOF layout are ~15 MB and ~30 us
#: per call, where the LP fallback (~1 ms) stops being much slower. Real layouts have tens to hundreds.
MAX_FACETS = 20_000
#: Column subsets enumerated at most (batched SVDs of k x (k-1) matrices; ~2 s at this size).
MAX_SUBSETS = 200_000
#: Rows per block in :meth:`ExactMap.thrust_many` on the gather path (few non-degenerate facets): small
#: enough for the (rows x F m) candidates to stay in cache (measured best on Odin: 1024-16384).
CHUNK = 4_096
#: Multiply-adds per matrix product in the batch paths, below OpenBLAS's threading threshold (see _product).
_SINGLE_THREAD_WORK = 2**17
#: On the grouped path a block holds up to this many score entries (rows x facets, 32 MB), between
#: CHUNK and 2^18 rows: large blocks amortise the per-facet work (degenerate layouts have thousands of
#: composed sub-facets) while bounding the memory.
GROUPED_ENTRIES = 2**22
#: thrust_many computes all F candidate thrusts of a block at once (one product, then a gather) when no
#: facet is degenerate and F m is at most this (Odin: 48); beyond, rows are grouped by facet (measured).
FLAT_LIMIT = 64
#: Box corners enumerated at most by :meth:`Attainable.vertices` (2^14: 14 live thrusters).
MAX_CORNERS = 2**14


class LayoutError(AllocationInputError):
    """An effectiveness matrix or weight vector that is not finite, of the wrong shape or out of range."""


class _TooManyFacets(Exception):
    """Internal: the layout exceeds MAX_FACETS or MAX_SUBSETS."""


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.setflags(write=False)
    return array


# --------------------------------------------------------------------------------------------- validation


def _layout(effectiveness: object, weights: object) -> tuple[np.ndarray, np.ndarray]:
    try:
        b = np.array(effectiveness, dtype=float)
    except (TypeError, ValueError) as error:
        raise LayoutError(f"effectiveness is not a numeric matrix: {error}") from None
    if b.ndim != 2 or 0 in b.shape:
        raise LayoutError(f"effectiveness must be a non-empty k x m matrix, got shape {b.shape}")
    if not np.all(np.isfinite(b)):
        raise LayoutError("effectiveness has non-finite entries")
    m = b.shape[1]
    if weights is None:
        return b, np.ones(m)
    try:
        w = np.array(weights, dtype=float)
    except (TypeError, ValueError) as error:
        raise LayoutError(f"weights are not numeric: {error}") from None
    if w.shape != (m,):
        raise LayoutError(f"weights must have shape ({m},) for {m} thrusters, got {w.shape}")
    if not np.all(np.isfinite(w)):
        raise LayoutError("weights have non-finite entries")
    if np.any((w < 0.0) | (w > 1.0)):
        raise LayoutError(f"weights must lie in [0, 1], got {w.tolist()}")
    return b, w


# ------------------------------------------------------------------------------------ utilisation helpers


def utilisation(thrust: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray | float:
    """u(T) = max_i max(T_i / upper_i, T_i / lower_i): the smallest t with T in t [lower, upper].

    Parameters
    ----------
    thrust : (m,) or (N, m)
    lower, upper : (m,) or scalars, lower < 0 < upper

    Returns
    -------
    float for one thrust vector, (N,) for rows.
    """
    t = np.asarray(thrust, dtype=float)
    value = np.maximum(t / upper, t / lower).max(axis=-1, initial=0.0)
    return float(value) if t.ndim == 1 else value


def direction_preserving(thrust: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """T / u(T) where u(T) > 1, else T (row-wise for (N, m)): the project's one direction-preserving scaling.

    With symmetric bounds [-1, 1] this is T / max(1, ||T||_inf). The direction of T, hence of A T, is kept
    and the result lies in [lower, upper].
    """
    t = np.asarray(thrust, dtype=float)
    u = np.maximum(t / upper, t / lower).max(axis=-1, initial=0.0)
    return t / np.maximum(u, 1.0)[..., None] if t.ndim == 2 else t / max(float(u), 1.0)


# ---------------------------------------------------------------------------------------------- facets


def spanned_planes(a: np.ndarray, limit: int | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Distinct hyperplanes spanned by columns of ``a`` (k x n, full row rank, nonzero columns, k >= 2).

    Returns unit normals (Q, k), in-plane masks (Q, n) and orthonormal bases of the planes (Q, k, k-1);
    each normal and basis is recomputed from all the plane's columns (module docstring, "Facets").
    More than ``limit`` planes raise the internal ``_TooManyFacets``.
    """
    k, n = a.shape
    subsets = np.array(list(itertools.combinations(range(n), k - 1)), dtype=np.intp)
    u, sigma, _ = np.linalg.svd(np.transpose(a[:, subsets], (1, 0, 2)), full_matrices=True)
    spanning = rank_of_singular_values(sigma) == k - 1
    normals = u[spanning, :, -1]
    norms = np.linalg.norm(a, axis=0)
    masks = np.abs(normals @ a) <= PLANE_TOL * norms
    if n <= 62:  # distinct masks by their bit codes (np.unique over rows sorts a structured view, slower)
        codes = masks.astype(np.int64) @ (np.int64(1) << np.arange(n, dtype=np.int64))
        unique = masks[np.unique(codes, return_index=True)[1]]
    else:
        unique = np.unique(masks, axis=0)
    if limit is not None and unique.shape[0] > limit:
        raise _TooManyFacets
    out_normals = np.empty((unique.shape[0], k))
    bases = np.empty((unique.shape[0], k, k - 1))
    sizes = unique.sum(axis=1)
    for size in np.unique(sizes):  # one batched SVD per in-plane count
        rows = np.flatnonzero(sizes == size)
        picked = np.transpose(a[:, np.nonzero(unique[rows])[1].reshape(rows.size, size)], (1, 0, 2))
        left = np.linalg.svd(picked, full_matrices=True)[0]
        out_normals[rows], bases[rows] = left[:, :, k - 1], left[:, :, : k - 1]
    return out_normals, unique, bases


def _planes(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`spanned_planes` within ``MAX_SUBSETS`` and ``MAX_FACETS`` (1-D layouts: the one plane {0})."""
    k, n = a.shape
    if k == 1:
        return np.ones((1, 1)), np.zeros((1, n), dtype=bool), np.zeros((1, 1, 0))
    if math.comb(n, k - 1) > MAX_SUBSETS:
        raise _TooManyFacets
    return spanned_planes(a, MAX_FACETS // 2)


@dataclass(frozen=True)
class _Level:
    """The facets of one full-row-rank layout (k x n) with bounds, and its maps (one level of the nesting).

    ``scaled`` (F, k) are the g_f; ``maps`` (F, n, k) the M_f; ``nested[f]`` is ``None`` for a
    non-degenerate facet, else (in-plane indices, L_f (k-1 x k) giving the sub-demand Q^T r, sub-level).
    """

    scaled: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    planes: np.ndarray  # (F, n) in-plane masks
    maps: np.ndarray
    nested: tuple[tuple[np.ndarray, np.ndarray, _Level] | None, ...]

    @classmethod
    def build(cls, a: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> _Level:
        k, n = a.shape
        plane_normals, masks, bases = _planes(a)
        count = 2 * plane_normals.shape[0]
        scaled, normals = np.empty((count, k)), np.empty((count, k))
        offsets, maps = np.empty(count), np.zeros((count, n, k))
        planes = np.repeat(masks, 2, axis=0)
        nested: list[tuple[np.ndarray, np.ndarray, _Level] | None] = []  # one per facet
        eye = np.eye(k)
        for row, (h0, mask, basis) in enumerate(zip(plane_normals, masks, bases, strict=True)):
            inside = np.flatnonzero(mask)
            outside = np.flatnonzero(~mask)
            a_in, a_out = a[:, inside], a[:, outside]
            pinv = np.linalg.pinv(a_in) if inside.size == k - 1 else None
            sub = None
            if pinv is None:
                sub = _Level.build(basis.T @ a_in, lower[inside], upper[inside])
            for sign, f in ((1.0, 2 * row), (-1.0, 2 * row + 1)):
                h = sign * h0
                s = h @ a_out
                at = np.where(s > 0.0, upper[outside], lower[outside])
                d = float(s @ at)
                g = h / d
                normals[f], offsets[f], scaled[f] = h, d, g
                maps[f, outside] = np.outer(at, g)
                residual = eye - np.outer(a_out @ at, g)  # tau -> r, in the plane
                if sub is None:
                    assert pinv is not None  # non-degenerate: the free thrusters solve a square system
                    maps[f, inside] = pinv @ residual
                    nested.append(None)
                else:
                    nested.append((inside, _frozen(basis.T @ residual), sub))
        return cls(
            _frozen(scaled),
            _frozen(normals),
            _frozen(offsets),
            _frozen(planes),
            _frozen(maps),
            tuple(nested),
        )


@dataclass(frozen=True)
class _Node:
    """A degenerate facet's nested map, composed down to maps of the top-level demand tau.

    ``scores`` (F', k): the sub-level's g' . (L tau) as rows acting on tau; ``maps[j]`` (m, k): the whole
    thrust for sub-facet j when ``children[j]`` is ``None``, else ``children[j]`` goes one level deeper.
    """

    scores: np.ndarray
    maps: tuple[np.ndarray, ...]
    children: tuple[_Node | None, ...]

    @classmethod
    def compose(cls, level: _Level, base: np.ndarray, inside: np.ndarray, linear: np.ndarray) -> _Node:
        """``base`` (m, k) fixes the thrusters outside the face; ``level`` acts on x = ``linear`` tau and
        fills the thrusters ``inside`` (indices into m)."""
        maps: list[np.ndarray] = []
        children: list[_Node | None] = []
        for f, sub_map in enumerate(level.maps):
            full = base.copy()
            full[inside] += sub_map @ linear
            nested = level.nested[f]
            if nested is None:
                children.append(None)
            else:
                sub_inside, sub_linear, sub_level = nested
                children.append(cls.compose(sub_level, full, inside[sub_inside], sub_linear @ linear))
            maps.append(_frozen(full))
        return cls(_frozen(level.scaled @ linear), tuple(maps), tuple(children))

    @property
    def leaves(self) -> int:
        return sum(1 if child is None else child.leaves for child in self.children)

    def thrust(self, demand: np.ndarray) -> np.ndarray:
        node = self
        while True:
            j = node.scores.dot(demand).argmax()
            child = node.children[j]
            if child is None:
                return node.maps[j].dot(demand)
            node = child

    def many(self, x: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Rows x (N, k) -> thrust (N, m), grouped by sub-facet."""
        return _grouped(x, _product(x, self.scores.T).argmax(axis=1), self.maps, self.children, out)


def _product(x: np.ndarray, right: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """x @ right (into ``out`` if given) in row blocks small enough for BLAS to stay on one thread.

    OpenBLAS threads a product once rows x k x columns exceeds ~2.6e5; on a busy machine its threads
    then fight the rest of the work (measured: 1.1e6 instead of 8e6 rows/s on Odin, 2 shared cores).
    """
    if out is None:
        out = np.empty((x.shape[0], right.shape[1]))
    step = max(1, _SINGLE_THREAD_WORK // max(1, right.shape[0] * right.shape[1]))
    for start in range(0, x.shape[0], step):
        np.matmul(x[start : start + step], right, out=out[start : start + step])
    return out


def _grouped(
    x: np.ndarray,
    facet: np.ndarray,
    maps: tuple[np.ndarray, ...],
    children: tuple[_Node | None, ...],
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Rows x (N, k) with their facets (N,) -> thrust (N, m) (into ``out`` if given).

    The rows are sorted by facet once (one gather, one scatter); each facet present then works on a
    contiguous slice: one product, or its nested map, written in place.
    """
    if out is None:
        out = np.empty((x.shape[0], maps[0].shape[0]))
    order = np.argsort(facet)
    counts = np.bincount(facet, minlength=len(maps))
    ends = np.cumsum(counts)
    ordered = x[order]
    result = np.empty_like(out)
    for f in np.flatnonzero(counts):
        part = slice(ends[f] - counts[f], ends[f])
        child = children[f]
        if child is None:
            _product(ordered[part], maps[f].T, out=result[part])
        else:
            child.many(ordered[part], out=result[part])
    out[order] = result
    return out


@dataclass(frozen=True)
class Facets:
    """Facets h_f . x <= d_f of an attainable set: ``normals`` (F, k) unit, ``offsets`` (F,) > 0.

    For a rank-deficient B W the normals lie in its range (dimension r < k) and describe Z only together
    with x in range(B W). ``in_plane`` (F, m) marks the thrusters whose columns lie in each facet's plane
    (P(h_f); dead thrusters are never marked).
    """

    normals: np.ndarray
    offsets: np.ndarray
    in_plane: np.ndarray

    @property
    def scaled(self) -> np.ndarray:
        """g_f = h_f / d_f (F, k): the gauge is max_f g_f . tau."""
        return self.normals / self.offsets[:, None]

    def __len__(self) -> int:
        return int(self.offsets.shape[0])


@dataclass(frozen=True)
class _Reduced:
    """B diag(w) reduced to live thrusters and its range: what every entry point computes first."""

    alive: np.ndarray  # (m,) bool
    live: np.ndarray  # k x n_live
    basis: np.ndarray  # k x r, orthonormal basis of the range
    reduced: np.ndarray  # r x n_live = basis^T live

    @classmethod
    def of(cls, b: np.ndarray, w: np.ndarray) -> _Reduced:
        columns = b * w
        alive = live_thrusters(b, w)
        live = columns[:, alive]
        if live.shape[1] == 0:
            return cls(alive, live, np.zeros((b.shape[0], 0)), np.zeros((0, 0)))
        u, sigma, _ = np.linalg.svd(live, full_matrices=False)
        rank = int(rank_of_singular_values(sigma))
        basis = u[:, :rank]
        if rank == b.shape[0]:
            basis = np.eye(rank)  # full rank: work in the original coordinates
        return cls(_frozen(alive), _frozen(live), _frozen(basis), _frozen(basis.T @ live))

    @property
    def rank(self) -> int:
        return int(self.basis.shape[1])

    def off_range(self, x: np.ndarray) -> np.ndarray:
        """Rows of x (N, k) farther than RANGE_TOL ||x|| from range(B W)."""
        if self.rank == x.shape[1]:
            return np.zeros(x.shape[0], dtype=bool)
        distance = np.linalg.norm(x - (x @ self.basis) @ self.basis.T, axis=1)
        return distance > RANGE_TOL * np.linalg.norm(x, axis=1)


def _as_rows(demands: object, k: int) -> tuple[np.ndarray, bool]:
    x = np.asarray(demands, dtype=float)
    single = x.ndim == 1
    x = np.atleast_2d(x)
    if x.ndim != 2 or x.shape[1] != k:
        raise LayoutError(f"demands must have shape ({k},) or (N, {k}), got {np.asarray(demands).shape}")
    return x, single


# ------------------------------------------------------------------------------------------ attainable set


@dataclass(frozen=True)
class Attainable:
    """The attainable set Z = B W [lower, upper] of a layout: its facets, gauge and vertices.

    Build it with :func:`attainable`. ``facets`` is ``None`` when the layout exceeds ``MAX_FACETS`` (the
    gauge is then computed by LP, row by row).
    """

    effectiveness: np.ndarray
    weights: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    facets: Facets | None
    _reduced: _Reduced = field(repr=False)
    _scaled: np.ndarray | None = field(repr=False)  # (F, k) g_f in the full space

    def gauge(self, demands: object) -> np.ndarray | float:
        """t*(tau): the least t with tau in t Z, per row of (N, k), or a float for (k,).

        ``inf`` where tau leaves range(B W) (beyond ``RANGE_TOL`` relative), 0 for tau = 0.
        """
        x, single = _as_rows(demands, self.effectiveness.shape[0])
        red = self._reduced
        if red.rank == 0:
            t = np.where(np.linalg.norm(x, axis=1) > 0.0, np.inf, 0.0)
        elif self._scaled is not None:
            t = np.maximum(_product(x, self._scaled.T).max(axis=1), 0.0)
        else:
            low, high = self.lower[red.alive], self.upper[red.alive]
            t = np.array([linf_lp(red.reduced, red.basis.T @ row, low, high).t for row in x])
        t = np.where(red.off_range(x), np.inf, t)
        return float(t[0]) if single else t

    def contains(self, demands: object, tol: float = 1e-9) -> np.ndarray | bool:
        """Whether tau lies in Z: gauge <= 1 + tol (per row, or a bool for one demand)."""
        inside = np.asarray(self.gauge(demands)) <= 1.0 + tol
        return bool(inside) if inside.ndim == 0 else inside

    def vertices(self) -> np.ndarray:
        """(V, k) vertices of Z: the box-corner images A c on which facets meeting in a point are tight.

        Enumerates the 2^n_live corners (at most ``MAX_CORNERS``); any k. A corner image is a vertex when the
        normals of the facets it lies on span the range of B W.
        """
        red = self._reduced
        k = self.effectiveness.shape[0]
        n = red.live.shape[1]
        if red.rank == 0:
            return np.zeros((1, k))
        if 2**n > MAX_CORNERS or self._scaled is None:
            raise LayoutError(f"vertex enumeration is limited to {MAX_CORNERS} corners and MAX_FACETS facets")
        low, high = self.lower[red.alive], self.upper[red.alive]
        corners = np.array(list(itertools.product((0, 1), repeat=n)), dtype=bool)
        points = np.where(corners, high, low) @ red.live.T
        g = self._scaled @ red.basis  # facets in range coordinates (F, r)
        scores = points @ self._scaled.T
        tight = scores >= 1.0 - 1e-9
        keep = np.zeros(points.shape[0], dtype=bool)
        for start in range(0, points.shape[0], 512):
            stack = tight[start : start + 512, :, None] * g[None]
            keep[start : start + 512] = np.linalg.matrix_rank(stack, tol=1e-9 * np.abs(g).max()) == red.rank
        chosen = points[keep]
        _, first = np.unique(np.round(chosen, 12), axis=0, return_index=True)
        return chosen[np.sort(first)]


def attainable(effectiveness: object, weights: object = None, bounds: object = None) -> Attainable:
    """The attainable set of B (k x m) with weights w (default ones) and bounds (lower, upper).

    Parameters
    ----------
    effectiveness : (k, m) array
    weights : (m,) in [0, 1], optional
    bounds : (lower, upper), each a scalar or (m,); default (-1, 1). lower < 0 < upper.

    Raises
    ------
    BoundsError
        Bounds not finite, of the wrong shape, or with lower_i >= 0 or upper_i <= 0.
    LayoutError
        An effectiveness or weights that is not finite, of the wrong shape or out of [0, 1].
    """
    b, w = _layout(effectiveness, weights)
    lower, upper = check_bounds(bounds, b.shape[1])
    red = _Reduced.of(b, w)
    facets = scaled = None
    if red.rank:
        try:
            level = _Level.build(red.reduced, lower[red.alive], upper[red.alive])
        except _TooManyFacets:
            level = None
        if level is not None:
            in_plane = np.zeros((level.planes.shape[0], b.shape[1]), dtype=bool)
            in_plane[:, red.alive] = level.planes
            facets = Facets(
                _frozen(level.normals @ red.basis.T), _frozen(level.offsets.copy()), _frozen(in_plane)
            )
            scaled = _frozen(level.scaled @ red.basis.T)
    return Attainable(_frozen(b), _frozen(w), _frozen(lower), _frozen(upper), facets, red, scaled)


# --------------------------------------------------------------------------------------------------- LP


@dataclass(frozen=True)
class LpResult:
    """An answer of :func:`linf_lp`.

    ``thrust`` (n,), ``t`` its utilisation u(T), ``residual`` A T - tau (k,), ``status`` "optimal",
    "least-residual" (tau not reachable in the box: min ||A T - tau||_1 instead) or "failed: ...", and
    ``ok`` whether a thrust was found.
    """

    thrust: np.ndarray
    t: float
    residual: np.ndarray
    status: str
    ok: bool


_HIGHS = {"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10}


def linf_lp(
    a: np.ndarray,
    tau: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    box_lower: np.ndarray | None = None,
    box_upper: np.ndarray | None = None,
) -> LpResult:
    """min t  s.t.  A T = tau,  lower t <= T <= upper t  (and box_lower <= T <= box_upper), by HiGHS.

    The per-call box (e.g. rate limits T_prev +- rate dt clipped to the static bounds) need not contain 0.
    When no T in the box meets A T = tau, a second LP minimises ||A T - tau||_1 in the box with the
    utilisation dropped (status "least-residual"; ``t`` is then the utilisation of whichever
    least-residual T HiGHS returns, not minimised among them). Also the fallback of :class:`ExactMap` beyond
    ``MAX_FACETS``.

    Parameters
    ----------
    a : (k, n)
    tau : (k,)
    lower, upper : (n,) or scalars, lower < 0 < upper
    box_lower, box_upper : (n,) or scalars, optional; ``None`` is unbounded on that side

    Returns
    -------
    LpResult
    """
    from scipy.optimize import linprog  # imported here: it costs `import allocators` ~0.35 s

    a = np.asarray(a, dtype=float)
    tau = np.asarray(tau, dtype=float)
    k, n = a.shape
    low, high = np.broadcast_to(lower, (n,)).astype(float), np.broadcast_to(upper, (n,)).astype(float)
    box_low = np.full(n, -np.inf) if box_lower is None else np.broadcast_to(box_lower, (n,)).astype(float)
    box_high = np.full(n, np.inf) if box_upper is None else np.broadcast_to(box_upper, (n,)).astype(float)
    if np.any(box_low > box_high):
        raise BoundsError(f"box_lower > box_upper at thrusters {np.flatnonzero(box_low > box_high).tolist()}")
    box = [
        (None if lo == -np.inf else lo, None if hi == np.inf else hi)
        for lo, hi in zip(box_low, box_high, strict=True)
    ]
    eye = np.eye(n)
    result = linprog(
        c=np.r_[np.zeros(n), 1.0],
        A_ub=np.block([[eye, -high[:, None]], [-eye, low[:, None]]]),
        b_ub=np.zeros(2 * n),
        A_eq=np.hstack([a, np.zeros((k, 1))]),
        b_eq=tau,
        bounds=[*box, (0.0, None)],
        method="highs",
        options=_HIGHS,
    )
    if result.status == 0:
        thrust = _frozen(np.array(result.x[:n]))
        residual_vector = _frozen(a @ thrust - tau)
        return LpResult(thrust, float(utilisation(thrust, low, high)), residual_vector, "optimal", True)
    if result.status != 2:
        return LpResult(np.zeros(n), math.nan, -tau, f"failed: {result.message}", False)
    residual = linprog(  # x = [T, p, q]: A T - p + q = tau, min sum(p + q)
        c=np.r_[np.zeros(n), np.ones(2 * k)],
        A_eq=np.hstack([a, -np.eye(k), np.eye(k)]),
        b_eq=tau,
        bounds=[*box] + [(0.0, None)] * (2 * k),
        method="highs",
        options=_HIGHS,
    )
    if residual.status != 0:
        return LpResult(np.zeros(n), math.nan, -tau, f"failed: {residual.message}", False)
    thrust = _frozen(np.array(residual.x[:n]))
    residual_vector = _frozen(a @ thrust - tau)
    return LpResult(thrust, float(utilisation(thrust, low, high)), residual_vector, "least-residual", True)


# ------------------------------------------------------------------------------------------- exact map


@dataclass(frozen=True)
class ExactMap:
    """The explicit piecewise-linear minimum-utilisation map of one (B, w, bounds); immutable, thread-safe.

    Build it with :meth:`build`. ``thrust`` returns the lexicographic optimum, direction-preserved outside
    the attainable set; dead thrusters get 0; a rank-deficient B W delivers the demand's projection on its
    range. ``explicit`` is False beyond ``MAX_FACETS`` (each call is then an LP).
    """

    effectiveness: np.ndarray
    weights: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    explicit: bool
    rank_deficient: bool
    facet_count: int
    _reduced: _Reduced = field(repr=False)
    _scaled: np.ndarray = field(repr=False)  # (F, k) g_f in full coordinates
    _maps: tuple[np.ndarray, ...] = field(repr=False)  # F of (m, k): M_f in full coordinates
    _tree: tuple[_Node | None, ...] = field(repr=False)  # per facet: None, or its composed nested map
    _flat: np.ndarray | None = field(repr=False)  # (k, F m): all M_f side by side, if few and non-degenerate

    @classmethod
    def build(
        cls, effectiveness: object, weights: object = None, lower: object = -1.0, upper: object = 1.0
    ) -> ExactMap:
        """Enumerate the facets and precompute every M_f (and the nested maps of degenerate facets).

        The nested maps of a degenerate facet are composed into maps of tau itself, so a call descends
        them with one (F' x k) product and argmax per level and one (m x k) product at the end. Their
        leaves count against ``MAX_FACETS`` as well.

        Parameters
        ----------
        effectiveness : (k, m)
        weights : (m,) in [0, 1], or None for ones
        lower, upper : (m,) or scalars with lower < 0 < upper

        Raises
        ------
        BoundsError, LayoutError
        """
        b, w = _layout(effectiveness, weights)
        k, m = b.shape
        low, high = check_bounds((lower, upper), m)
        red = _Reduced.of(b, w)
        level = maps = tree = None
        if red.rank:
            try:
                level = _Level.build(red.reduced, low[red.alive], high[red.alive])
                maps, tree = cls._compose(level, red, m)
            except _TooManyFacets:
                level = None
        if level is None or maps is None or tree is None:  # rank 0 (zero thrust) or the LP path
            scaled, maps, tree, count = np.zeros((1, k)), (_frozen(np.zeros((m, k))),), (None,), 0
        else:
            scaled, count = level.scaled @ red.basis.T, int(level.scaled.shape[0])
        flat = None
        if not any(tree) and len(maps) * m <= FLAT_LIMIT:
            flat = _frozen(np.stack(maps).transpose(2, 0, 1).reshape(k, len(maps) * m))
        return cls(
            _frozen(b),
            _frozen(w),
            _frozen(low),
            _frozen(high),
            level is not None or red.rank == 0,
            red.rank < k,
            count,
            red,
            _frozen(scaled),
            maps,
            tree,
            flat,
        )

    @staticmethod
    def _compose(
        level: _Level, red: _Reduced, m: int
    ) -> tuple[tuple[np.ndarray, ...], tuple[_Node | None, ...]]:
        """The top level's maps in full coordinates (m x k, acting on tau), and the composed nested maps."""
        alive = np.flatnonzero(red.alive)
        maps, tree = [], []
        leaves = 0
        for f, live_map in enumerate(level.maps):
            full = np.zeros((m, red.basis.shape[0]))
            full[alive] = live_map @ red.basis.T
            nested = level.nested[f]
            node = None
            if nested is not None:
                inside, linear, sub = nested
                node = _Node.compose(sub, full, alive[inside], linear @ red.basis.T)
            leaves += 1 if node is None else node.leaves
            if leaves > MAX_FACETS:
                raise _TooManyFacets
            maps.append(_frozen(full))
            tree.append(node)
        return tuple(maps), tuple(tree)

    def thrust(self, demand: np.ndarray) -> np.ndarray:
        """The allocation for one demand (k,) -> (m,): lexicographic optimum, direction-preserved if t* > 1.

        The hot path: no validation. A non-degenerate facet costs one (F x k) product, an argmax and one
        (m x k) product; a degenerate one a product and an argmax more per nesting level.
        """
        return self.solve(demand)[0]

    def solve(self, demand: np.ndarray) -> tuple[np.ndarray, float]:
        """(thrust, t*) for one demand: :meth:`thrust` and :meth:`optimum` from one facet search.

        The demand is first scaled to a largest entry of 1 (the map is positively homogeneous: T(c tau) =
        c T(tau) for c > 0), so no product overflows, and the thrust is clipped to the bounds against
        rounding. For a rank-deficient B W a controllable part below ``RANGE_TOL`` of the demand is
        rounding noise of the projection and counts as zero.
        """
        x = np.asarray(demand, dtype=float)
        peak = float(np.max(np.abs(x), initial=0.0))
        if peak == 0.0 or (self.rank_deficient and self._uncontrollable(x / peak)):
            return np.zeros(self.effectiveness.shape[1]), 0.0
        x = x / peak
        if not self.explicit:
            thrust, t = self._lp_solve(x)
        else:
            scores = self._scaled.dot(x)  # ndarray.dot: ~0.3 us less than @ on these sizes (measured)
            f = scores.argmax()
            node = self._tree[f]
            thrust = self._maps[f].dot(x) if node is None else node.thrust(x)
            t = max(float(scores[f]), 0.0)
        optimum = peak * t
        thrust *= peak if optimum <= 1.0 else 1.0 / t
        np.minimum(thrust, self.upper, out=thrust)
        np.maximum(thrust, self.lower, out=thrust)
        return thrust, optimum

    def _uncontrollable(self, x: np.ndarray) -> bool:
        red = self._reduced
        if red.rank == 0:
            return True
        return bool(np.linalg.norm(red.basis.T @ x) <= RANGE_TOL * np.linalg.norm(x))

    def optimum(self, demand: np.ndarray) -> np.ndarray | float:
        """t* of the demand's controllable part (its projection on range(B W)), unscaled.

        A float for one demand (k,), an array (N,) for rows (N, k).
        """
        x = np.asarray(demand, dtype=float)
        if not self.explicit:
            red = self._reduced
            low, high = self.lower[red.alive], self.upper[red.alive]
            values = [linf_lp(red.reduced, red.basis.T @ row, low, high).t for row in np.atleast_2d(x)]
            return values[0] if x.ndim == 1 else np.array(values)
        scores = np.maximum((x @ self._scaled.T).max(axis=-1), 0.0)
        return float(scores) if x.ndim == 1 else scores

    def thrust_many(self, demands: np.ndarray) -> np.ndarray:
        """Rows (N, k) -> (N, m), vectorised in blocks (``CHUNK``, ``GROUPED_ENTRIES``), grouped by facet."""
        return self.solve_many(demands)[0]

    def solve_many(self, demands: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(thrust (N, m), t* (N,)) for rows (N, k): :meth:`thrust_many` and :meth:`optimum` in one pass."""
        x = np.asarray(demands, dtype=float)
        out = np.empty((x.shape[0], self.effectiveness.shape[1]))
        optimum = np.empty(x.shape[0])
        if not self.explicit:
            for row, demand in enumerate(x):
                out[row], optimum[row] = self.solve(demand)
            return out, optimum
        step = (
            CHUNK
            if self._flat is not None
            else int(np.clip(GROUPED_ENTRIES // len(self._maps), CHUNK, 2**18))
        )
        for start in range(0, x.shape[0], step):
            raw = x[start : start + step]
            peak = np.max(np.abs(raw), axis=1, initial=0.0)
            scale = np.where(peak > 0.0, peak, 1.0)
            block = raw / scale[:, None]
            if self.rank_deficient:  # rounding noise of the projection is no demand (see solve)
                controllable = np.linalg.norm(block @ self._reduced.basis, axis=1)
                block[controllable <= RANGE_TOL * np.linalg.norm(block, axis=1)] = 0.0
            scores = _product(block, self._scaled.T)
            facet = scores.argmax(axis=1)
            t = np.maximum(np.take_along_axis(scores, facet[:, None], axis=1)[:, 0], 0.0)
            values = self._rows(block, facet)
            with np.errstate(over="ignore"):  # t* beyond the largest float is inf, as on the single path
                optimum_rows = scale * t
            factor = np.where(optimum_rows <= 1.0, scale, 1.0 / np.where(t > 0.0, t, 1.0))
            values *= factor[:, None]
            np.clip(values, self.lower, self.upper, out=values)
            out[start : start + step] = values
            optimum[start : start + step] = optimum_rows
        return out, optimum

    def _rows(self, block: np.ndarray, facet: np.ndarray) -> np.ndarray:
        flat = self._flat
        if flat is not None:  # few facets, none degenerate: every candidate by one product, then a gather
            m = self.effectiveness.shape[1]
            every = _product(block, flat)  # (n, F m)
            rows = np.arange(block.shape[0]) * flat.shape[1]
            return every.ravel()[(rows + facet * m)[:, None] + np.arange(m)]
        return _grouped(block, facet, self._maps, self._tree)

    def _lp_solve(self, demand: np.ndarray) -> tuple[np.ndarray, float]:
        """(T*, t*) by LP for a demand scaled to a largest entry of 1 (see :meth:`solve`)."""
        red = self._reduced
        thrust = np.zeros(self.effectiveness.shape[1])
        low, high = self.lower[red.alive], self.upper[red.alive]
        result = linf_lp(red.reduced, red.basis.T @ demand, low, high)
        if not result.ok:
            raise RuntimeError(f"the LP fallback failed: {result.status}")
        thrust[red.alive] = result.thrust
        return thrust, result.t
