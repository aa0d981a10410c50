"""The exact map's kernel compiled by numba: :func:`allocators.kernel.evaluate` over the same flat tables.

Optional (``pip install auv-allocation[numba]``). :data:`AVAILABLE` says whether numba imports; the
functions here are then compiled on first use (cached on disk by numba). The arithmetic is the numpy
kernel's, loop by loop, so the two agree to rounding (tests/test_kernel.py compares them on every layout).
"""

from __future__ import annotations

import importlib.util
import os
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from functools import partial
from typing import Any, NamedTuple

import numpy as np

from allocators.kernel import UNSAFE_CODE, FlatTables
from allocators.results import Outcome

__all__ = ["AVAILABLE", "Compiled", "Tree", "extended", "pack", "plan_array", "run_rows", "tree_size"]

AVAILABLE = importlib.util.find_spec("numba") is not None

if AVAILABLE:
    import numba

    _jit: Any = numba.njit(cache=True, nogil=True, error_model="numpy")
    _inline: Any = numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
else:  # pragma: no cover - exercised where numba is absent

    def _jit(function: Any) -> Any:
        return function

    _inline = _jit

#: What the kernel returns for t* when the thrust it wrote failed its check (not finite, or outside
#: [lower, upper]): the caller hands that demand to the safety net.
UNSAFE = -1.0
#: Row codes written by the batch kernels: the :class:`allocators.results.Outcome` values of ``linf``'s
#: two answers (beside :data:`allocators.kernel.UNSAFE_CODE` for a row whose thrust failed the check).
OPTIMAL, DIRECTION_PRESERVED = int(Outcome.OPTIMAL), int(Outcome.DIRECTION_PRESERVED)
# Packed layout (one int64 and one float64 array, so that a call unboxes few arguments: numba's dispatch
# costs ~0.1 us per argument). The int header holds sizes and the start of each table.
(_K, _M, _L, _P, _LEVELS, _COLUMNS, _CHILD, _IN_PLANE) = range(8)
(_VECTORS, _NORMAL, _PROJECTION, _SOLVE, _SUPPORT) = range(8, 13)
(_WALK, _CODES, _CODE_PLANES, _STARTS, _START_COUNT, _BUFFER) = range(13, 19)
_HEADER = 19
#: Fields per level in the int table: dimension, first and end plane, first and end column, the start of
#: its normals stored transposed (r x planes, so that the scores of all planes are one SIMD-able pass),
#: and the start of its per-unit-weight supports d(+h), d(-h) stored the same way (2 x n x planes: the
#: offsets of per-row weights in one pass over the planes, with independent sums).
_LEVEL_FIELDS = 7
#: Levels with at most this many planes are scored from the transposed normals into a scratch buffer.
SCAN_BUFFER = 4096
#: Level 0 is searched by the facet walk (below) instead of a scan when it has at least this many planes,
#: none degenerate: a scan of 42,504 planes of a 6 x 24 is memory-bound (~0.3 ms), a walk a few pivots
#: (measured on a random 6 x 12, 792 planes: the walk about halves the time of the scan).
WALK_PLANES = 256
#: Pivots at most before the walk gives up and the scan answers (it never answers wrong: see _walk).
WALK_PIVOTS = 64


def _walk_tables(tables: FlatTables, support: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(codes, plane of each code, start planes) for the facet walk of level 0, or empty arrays.

    A plane's code is the bit mask of its in-plane columns (local to level 0), sorted for binary search;
    the start planes are the best facets (unit weights) for the directions +-e_i and 32 fixed random ones.
    """
    t = tables
    p0, p1 = (int(v) for v in t.level_planes[0])
    c0, c1 = (int(v) for v in t.level_columns[0])
    n = c1 - c0
    empty = np.zeros(0, dtype=np.int64)
    if p1 - p0 < WALK_PLANES or n > 62 or np.any(t.child[p0:p1] >= 0):
        return empty, empty, empty
    bits = np.int64(1) << np.arange(n, dtype=np.int64)
    codes = t.in_plane[p0:p1, :n].astype(np.int64) @ bits
    order = np.argsort(codes)
    k = t.dofs
    directions = np.r_[np.eye(k), -np.eye(k), np.random.default_rng(0).normal(size=(32, k))]
    s = directions @ t.normal[p0:p1].T
    d = support[p0:p1, :, :n].sum(axis=2)
    scores = np.maximum(s / d[:, 0], -s / d[:, 1])
    starts = np.unique(p0 + scores.argmax(axis=1))
    return codes[order], (p0 + order).astype(np.int64), starts.astype(np.int64)


def pack(tables: FlatTables, support: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ints, floats): the tables and the per-unit-weight supports (kernel.Structure) in two flat arrays."""
    t = tables
    transposed: list[np.ndarray] = []
    starts_t, starts_s = [], []
    first = t.vectors.size + t.normal.size + t.projection.size + t.solve.size + support.size
    for level in range(t.levels):
        (p0, p1), (c0, c1) = t.level_planes[level], t.level_columns[level]
        starts_t.append(first + sum(block.size for block in transposed))
        transposed.append(np.ascontiguousarray(t.normal[p0:p1, : t.level_dim[level]].T).ravel())
        starts_s.append(first + sum(block.size for block in transposed))
        transposed.append(np.ascontiguousarray(np.transpose(support[p0:p1, :, : c1 - c0], (1, 2, 0))).ravel())
    levels = np.c_[t.level_dim, t.level_planes, t.level_columns, starts_t, starts_s].astype(np.int64).ravel()
    codes, code_planes, starts = _walk_tables(t, support)
    int_parts = [levels, t.columns, t.child, t.in_plane.astype(np.int64).ravel(), codes, code_planes, starts]
    float_parts = [part.ravel() for part in (t.vectors, t.normal, t.projection, t.solve, support)]
    header = np.zeros(_HEADER, dtype=np.int64)
    header[_K], header[_M], header[_L], header[_P] = t.dofs, t.thrusters, t.levels, t.planes
    start = _HEADER
    slots = (_LEVELS, _COLUMNS, _CHILD, _IN_PLANE, _CODES, _CODE_PLANES, _STARTS)
    for slot, part in zip(slots, int_parts, strict=True):
        header[slot], start = start, start + part.size
    header[_WALK], header[_START_COUNT] = codes.size, starts.size
    header[_BUFFER] = min(int(np.diff(t.level_planes, axis=1).max()), SCAN_BUFFER)
    start = 0
    for slot, part in zip((_VECTORS, _NORMAL, _PROJECTION, _SOLVE, _SUPPORT), float_parts, strict=True):
        header[slot], start = start, start + part.size
    return np.concatenate([header, *int_parts]), np.concatenate([*float_parts, *transposed])


def plan_array(lower: np.ndarray, upper: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """[lower (m), upper (m), valid (P)]: the first part of what one plan adds to the tables, kept per
    facet mask; rows with weights of their own read only this part, a plan of one weight vector the whole
    of :func:`extended`'s."""
    return np.concatenate([lower, upper, valid.astype(float)])


@_jit
def extended(prefix: np.ndarray, dense: np.ndarray, valid: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """[prefix, 1 / d(+h) (P), 1 / d(-h) (P), weights (m)]: the plan array of one weight vector, from
    :func:`plan_array`'s ``prefix``, the offsets d = ``dense`` @ w (``Structure.dense``, (2P, m): d(+h) of
    every plane, then d(-h)) and the weights (read by :func:`_into` from the end).

    A plane that is no facet (``valid`` False) gets 1 / inf = 0; a zero offset (a level whose out-of-plane
    thrusters are dead) 1 / 0 = inf, as numpy's division gives (``error_model="numpy"``: no exception).
    Compiled: a plan per fresh weight vector builds one (``prepare``), in one call instead of the numpy
    product, its reshape, the facet mask's pass and the inverses (``Structure.offsets``, whose offsets the
    compiled kernel does not need: :attr:`allocators.kernel_map.TableMap.offsets` derives them when
    asked)."""
    n, m = prefix.shape[0], weights.shape[0]
    planes = valid.shape[0]
    out = np.empty(n + 2 * planes + m)
    out[:n] = prefix
    for side in range(2):
        for p in range(planes):
            if not valid[p]:
                out[n + side * planes + p] = 0.0
                continue
            d = 0.0
            for j in range(m):
                d += dense[side * planes + p, j] * weights[j]
            out[n + side * planes + p] = 1.0 / d
    out[n + 2 * planes :] = weights
    return out


@_inline
def _score(
    ints: np.ndarray,
    floats: np.ndarray,
    plan: np.ndarray,
    local: np.ndarray,
    use_offsets: bool,
    x: np.ndarray,
    p: int,
    r: int,
    n: int,
    best: float,
) -> tuple[float, float]:  # pragma: no cover - compiled
    """(score, sign) of plane p for the level demand x, max(h.x / d(+h), -h.x / d(-h)), where it beats
    ``best``; (-inf, sign) where it does not or the plane is no facet.

    With per-row weights only the side of h with the sign of h.x can win (t* >= 0), so one offset sum,
    and a division only where it beats ``best`` (|s| > best d, d > 0)."""
    k, m, planes = ints[_K], ints[_M], ints[_P]
    s = 0.0
    for i in range(r):
        s += floats[ints[_NORMAL] + k * p + i] * x[i]
    if use_offsets:
        plus, minus = s * plan[2 * m + planes + p], -s * plan[2 * m + 2 * planes + p]
        value, side = (plus, 1.0) if plus >= minus else (minus, -1.0)
        return (value, side) if value > best else (-np.inf, side)
    if plan[2 * m + p] == 0.0:
        return -np.inf, 1.0
    side = 1.0 if s >= 0.0 else -1.0
    start = ints[_SUPPORT] + 2 * m * p + (0 if s >= 0.0 else m)
    d = 0.0
    for j in range(n):
        d += floats[start + j] * local[j]
    return (side * s / d, side) if side * s > best * d else (-np.inf, side)


@_jit
def _walk(
    ints: np.ndarray,
    floats: np.ndarray,
    plan: np.ndarray,
    local: np.ndarray,
    use_offsets: bool,
    x: np.ndarray,
    residual: np.ndarray,
) -> tuple[int, float, float]:  # pragma: no cover - compiled
    """(plane, sign, t*) of level 0 by a walk over facets (a dual simplex), or (-1, 0, 0) if it gives up.

    Every facet f gives a lower bound g_f . x <= t* (its inequality holds on the whole zonotope); its
    candidate thrust (out-of-plane thrusters at t g_f . x times their bound, in-plane ones solving the
    rest) is an optimum exactly when the in-plane thrusters are within t [lower, upper] too: that
    certificate ends the walk, so an answer is never wrong. Otherwise the most violated in-plane thruster
    j leaves the plane: of the planes spanned by the k - 2 others and one out-of-plane live thruster, the
    best-scoring one is next (the neighbour across that ridge improves the bound, as in the dual simplex).
    """
    k, m = ints[_K], ints[_M]
    base = ints[_LEVELS]
    r, c0, c1 = ints[base], ints[base + 3], ints[base + 4]
    n = c1 - c0
    o_columns, o_in, o_proj, o_vec, o_solve = (
        ints[_COLUMNS],
        ints[_IN_PLANE],
        ints[_PROJECTION],
        ints[_VECTORS],
        ints[_SOLVE],
    )
    codes, code_planes, count = ints[_CODES], ints[_CODE_PLANES], ints[_WALK]
    chosen, sign, t = -1, 1.0, -np.inf
    for q in range(ints[_START_COUNT]):
        p = ints[ints[_STARTS] + q]
        value, side = _score(ints, floats, plan, local, use_offsets, x, p, r, n, t)
        if value > t:
            chosen, sign, t = p, side, value
    for _ in range(WALK_PIVOTS):
        for i in range(r):
            residual[i] = x[i]
        code = 0
        for j in range(n):
            if ints[o_in + m * chosen + j]:
                code |= 1 << j
                continue
            column = ints[o_columns + c0 + j]
            wj = local[j]
            if wj > 0.0:
                rising = sign * floats[o_proj + m * chosen + j] > 0.0
                value = t * (plan[m + column] if rising else plan[column])
                for i in range(r):
                    residual[i] -= floats[o_vec + k * (c0 + j) + i] * wj * value
        worst, leaving = 1e-12, -1
        q = 0
        matrix = o_solve + k * k * chosen
        for j in range(n):
            if ints[o_in + m * chosen + j]:
                column = ints[o_columns + c0 + j]
                value = 0.0
                for i in range(r):
                    value += floats[matrix + k * q + i] * residual[i]
                value /= local[j]
                low, high = t * plan[column], t * plan[m + column]
                excess = max(value - high, low - value) / max(high - low, 1e-300)
                if excess > worst:
                    worst, leaving = excess, j
                q += 1
        if leaving < 0:
            return chosen, sign, t
        ridge = code & ~(1 << leaving)
        best, target, target_sign = t, -1, 1.0
        for j in range(n):
            if (code >> j) & 1 or local[j] <= 0.0:
                continue
            wanted = ridge | (1 << j)
            lo, hi = 0, count
            while lo < hi:
                mid = (lo + hi) // 2
                if ints[codes + mid] < wanted:
                    lo = mid + 1
                else:
                    hi = mid
            if lo == count or ints[codes + lo] != wanted:
                continue
            p = ints[code_planes + lo]
            value, side = _score(ints, floats, plan, local, use_offsets, x, p, r, n, best)
            if value > best:
                best, target, target_sign = value, p, side
        if target < 0:
            break
        chosen, sign, t = target, target_sign, best
    return -1, 0.0, 0.0


@_inline
def _scratch(ints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """:func:`_one`'s scratch: (work (3, max(k, m)), scores (3, the scan buffer): h.x, the scores and
    d(-h) of per-row weights)."""
    return np.empty((3, max(ints[_K], ints[_M]))), np.empty((3, ints[_BUFFER]))


@_inline
def _one(
    ints: np.ndarray,
    floats: np.ndarray,
    plan: np.ndarray,
    weights: np.ndarray,
    use_offsets: bool,
    demands: np.ndarray,
    out: np.ndarray,
    row: int,
    work: np.ndarray,
    scores: np.ndarray,
) -> float:  # pragma: no cover - compiled
    """Fill ``out[row]`` with the thrust of ``demands[row]`` and return t* (see kernel.evaluate), or
    :data:`UNSAFE` where that thrust is not finite and within [lower, upper] (the safety net's check, made
    here so that a checked call costs no second pass), or NaN for a non-finite demand.

    ``weights`` is (1, m) for weights shared by all rows, else (N, m); the plan's offsets are inverted
    (1 / d, 0 for a plane that is no facet) so that a score is one product. ``work`` (3, max(k, m)) is
    scratch: the level's demand, its residual and its columns' weights (gathered once per level).
    """
    w_row = row if weights.shape[0] > 1 else 0
    x, residual, local = work[0], work[1], work[2]
    k, m, planes = ints[_K], ints[_M], ints[_P]
    o_levels, o_columns, o_child, o_in = ints[_LEVELS], ints[_COLUMNS], ints[_CHILD], ints[_IN_PLANE]
    o_vec, o_proj, o_solve = ints[_VECTORS], ints[_PROJECTION], ints[_SOLVE]
    o_offsets = 2 * m + planes
    for i in range(m):
        out[row, i] = 0.0
    peak = 0.0
    for i in range(k):
        value = demands[row, i]
        if not np.isfinite(value):
            return np.nan  # the caller names the input
        peak = max(peak, abs(value))
    if peak == 0.0:
        return 0.0
    for i in range(k):
        x[i] = demands[row, i] / peak
    level = 0
    top = 0.0
    while True:
        base = o_levels + _LEVEL_FIELDS * level
        r, p0, p1, c0, c1 = ints[base], ints[base + 1], ints[base + 2], ints[base + 3], ints[base + 4]
        n = c1 - c0
        for j in range(n):
            local[j] = weights[w_row, ints[o_columns + c0 + j]]
        best = -np.inf
        chosen = p0
        sign = 1.0
        if level == 0 and ints[_WALK] > 0:
            walked, side, value = _walk(ints, floats, plan, local, use_offsets, x, residual)
            if walked >= 0:
                chosen, sign, best = walked, side, value
                p1 = p0  # no scan
        count = p1 - p0
        if 0 < count <= scores.shape[1]:  # all planes in vectorisable passes over views
            first = ints[base + 5]
            normals = floats[first : first + r * count].reshape(r, count)  # transposed: r x planes
            products, chosen_scores = scores[0], scores[1]
            for q in range(count):
                products[q] = 0.0
            for i in range(r):
                xi = x[i]
                for q in range(count):
                    products[q] += normals[i, q] * xi
            if use_offsets:
                inv_plus = plan[o_offsets + p0 : o_offsets + p1]
                inv_minus = plan[o_offsets + planes + p0 : o_offsets + planes + p1]
                for q in range(count):  # the side of h with the sign of h.x wins (1 / d >= 0)
                    value = products[q]
                    chosen_scores[q] = value * inv_plus[q] if value >= 0.0 else -value * inv_minus[q]
            else:  # per-row weights: d(+h) and d(-h) of every plane, then |h.x| / d of the side of h.x
                start = ints[base + 6]
                supports = floats[start : start + 2 * n * count].reshape(2, n, count)
                minus = scores[2]
                for q in range(count):
                    chosen_scores[q] = 0.0
                    minus[q] = 0.0
                for j in range(n):
                    wj = local[j]
                    for q in range(count):
                        chosen_scores[q] += supports[0, j, q] * wj
                        minus[q] += supports[1, j, q] * wj
                for q in range(count):
                    value = products[q]
                    d = chosen_scores[q] if value >= 0.0 else minus[q]
                    facet = plan[2 * m + p0 + q] != 0.0
                    chosen_scores[q] = abs(value) / d if facet else -np.inf
            found = 0
            for q in range(count):
                if chosen_scores[q] > best:
                    best, found = chosen_scores[q], q
            chosen = p0 + found
            sign = 1.0 if products[found] >= 0.0 else -1.0
            p1 = p0
        for p in range(p0, p1):
            value, side = _score(ints, floats, plan, local, use_offsets, x, p, r, n, best)
            if value > best:
                best, chosen, sign = value, p, side
        t = best
        if level == 0:
            top = t
        for i in range(r):
            residual[i] = x[i]
        for j in range(n):
            if ints[o_in + m * chosen + j]:
                continue
            column = ints[o_columns + c0 + j]
            wj = local[j]
            value = 0.0
            if wj > 0.0:
                rising = sign * floats[o_proj + m * chosen + j] > 0.0
                value = t * (plan[m + column] if rising else plan[column])
            out[row, column] = value
            for i in range(r):
                residual[i] -= floats[o_vec + k * (c0 + j) + i] * wj * value
        link = ints[o_child + chosen]
        matrix = o_solve + k * k * chosen
        if link < 0:
            q = 0
            for j in range(n):
                if ints[o_in + m * chosen + j]:
                    column = ints[o_columns + c0 + j]
                    value = 0.0
                    for i in range(r):
                        value += floats[matrix + k * q + i] * residual[i]
                    out[row, column] = value / local[j]
                    q += 1
            break
        for q in range(r - 1):
            value = 0.0
            for i in range(r):
                value += floats[matrix + k * q + i] * residual[i]
            x[q] = value
        level = link
    factor = peak if peak * top <= 1.0 else 1.0 / top
    safe = 0.0 <= top < np.inf
    for i in range(m):
        value = min(max(out[row, i] * factor, plan[i]), plan[m + i])
        out[row, i] = value
        safe &= plan[i] <= value <= plan[m + i]  # NaN fails: the safety net's check, in the kernel
    return peak * top if safe else UNSAFE


@_jit
def _rows(
    ints: np.ndarray,
    floats: np.ndarray,
    plan: np.ndarray,
    weights: np.ndarray,
    use_offsets: bool,
    demands: np.ndarray,
    out: np.ndarray,
    optimum: np.ndarray,
    codes: np.ndarray,
    first: int,
    end: int,
) -> int:  # pragma: no cover - compiled
    """Rows first..end-1 of ``demands`` (N, k) over the tables, ``weights`` (1, m) shared or (N, m), one
    row per demand: thrust into ``out``, t* into ``optimum`` (:func:`_one`), each row's code into
    ``codes`` (:data:`OPTIMAL`, :data:`DIRECTION_PRESERVED` for t* > 1, :data:`UNSAFE_CODE` where the
    thrust failed the check); returns how many failed."""
    work, scores = _scratch(ints)
    failed = 0
    for row in range(first, end):
        t = _one(ints, floats, plan, weights, use_offsets, demands, out, row, work, scores)
        optimum[row] = t
        if t >= 0.0:
            codes[row] = DIRECTION_PRESERVED if t > 1.0 else OPTIMAL
        else:  # UNSAFE, or NaN for a non-finite demand (callers pass checked demands)
            codes[row] = UNSAFE_CODE
            failed += 1
    return failed


# ------------------------------------------------------------------------------------ the composed tree
#
# For one weight vector every facet's thrust is linear in the (scaled) demand x, at every nesting level:
# a level is reached from x by a linear map L (r x k), its planes score (+-h L / d) . x, and a leaf's
# thrust is M x (kernel.LazyMap's composition, built here in full and compiled). A batch then costs, per
# row, the root's scores (vectorised over a block of rows), one short scan per nested level on its way
# down, and one product M x.

#: Rows whose root scores are computed together (the loops over them are what the compiler vectorises).
TREE_BLOCK = 64
#: The composed tree is built only up to this many map entries (leaves x k x m, 8 bytes each): the Heavy's
#: 3,744 leaves hold 180k; ArduSub's 90-degree frame (26,064 leaves, 1.25M) stays on the tables kernel.
TREE_ENTRIES = 1_000_000


def tree_size(tables: FlatTables) -> tuple[int, int, int]:
    """(nodes, planes, leaves) of the composed tree of the tables, every subtree counted (a plan's tree
    skips those under planes that are no facet: these are upper bounds), plus the shared zero leaf."""
    known: dict[int, tuple[int, int, int]] = {}

    def count(level: int) -> tuple[int, int, int]:
        if level not in known:
            p0, p1 = (int(v) for v in tables.level_planes[level])
            nodes, planes, leaves = 1, p1 - p0, 0
            for p in range(p0, p1):
                link = int(tables.child[p])
                if link < 0:
                    leaves += 2
                else:
                    sub = count(link)
                    nodes, planes, leaves = nodes + 2 * sub[0], planes + 2 * sub[1], leaves + 2 * sub[2]
            known[level] = (nodes, planes, leaves)
        return known[level]

    nodes, planes, leaves = count(0)
    return nodes, planes, leaves + 1


@_jit
def _compose(
    ints: np.ndarray, floats: np.ndarray, plan: np.ndarray, nodes: int, planes: int, leaves: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:  # pragma: no cover - compiled
    """The composed tree of the plan (``plan`` with offsets and weights), breadth first from the root:
    (first (nodes + 1,) each node's first plane, child (planes, 2) each facet's node, or -1 - leaf,
    normals (planes, k) the rows h L, inverse (planes, 2) 1 / d(+h) and 1 / d(-h), maps (leaves, k, m)
    each leaf's thrust map transposed). Leaf 0 is zero: the facets of planes that are no facet of the live
    zonotope (they score 0 and never win) point at it instead of a subtree."""
    k, m, count_planes = ints[_K], ints[_M], ints[_P]
    o_levels, o_columns, o_child, o_in = ints[_LEVELS], ints[_COLUMNS], ints[_CHILD], ints[_IN_PLANE]
    o_vec, o_normal, o_proj, o_solve = ints[_VECTORS], ints[_NORMAL], ints[_PROJECTION], ints[_SOLVE]
    weights = plan[plan.shape[0] - m :]
    first = np.zeros(nodes + 1, dtype=np.int64)
    child = np.full((planes, 2), -1, dtype=np.int64)
    normals = np.zeros((planes, k))
    inverse = np.zeros((planes, 2))
    maps = np.zeros((leaves, k, m))
    level_of = np.zeros(nodes, dtype=np.int64)
    linear = np.zeros((nodes, k, k))  # x -> the node's demand (r x k)
    base = np.zeros((nodes, k, m))  # the thrust of the columns fixed above, as a map of x (transposed)
    for i in range(k):
        linear[0, i, i] = 1.0
    score, c = np.empty(k), np.empty(k)
    residual, full = np.empty((k, k)), np.empty((k, m))
    count, used, leaf = 1, 0, 1
    node = 0
    while node < count:
        level = level_of[node]
        at = o_levels + _LEVEL_FIELDS * level
        r, p0, p1, c0, c1 = ints[at], ints[at + 1], ints[at + 2], ints[at + 3], ints[at + 4]
        n = c1 - c0
        first[node] = used
        for p in range(p0, p1):
            q = used
            used += 1
            for i in range(k):
                value = 0.0
                for a in range(r):
                    value += floats[o_normal + k * p + a] * linear[node, a, i]
                normals[q, i] = value
            inverse[q, 0] = plan[2 * m + count_planes + p]
            inverse[q, 1] = plan[2 * m + 2 * count_planes + p]
            if plan[2 * m + p] == 0.0:
                continue  # no facet: both sides keep the zero leaf
            for side in range(2):
                sign = 1.0 - 2.0 * side
                for i in range(k):
                    score[i] = sign * normals[q, i] * inverse[q, side]  # t of this facet, a row on x
                full[:, :] = base[node]
                for a in range(r):
                    c[a] = 0.0
                for j in range(n):
                    column = ints[o_columns + c0 + j]
                    wj = weights[column]
                    if ints[o_in + m * p + j] or wj <= 0.0:
                        continue
                    rising = sign * floats[o_proj + m * p + j] > 0.0
                    bound = plan[m + column] if rising else plan[column]
                    for i in range(k):
                        full[i, column] += bound * score[i]
                    for a in range(r):
                        c[a] += bound * wj * floats[o_vec + k * (c0 + j) + a]
                for a in range(r):
                    for i in range(k):
                        residual[a, i] = linear[node, a, i] - c[a] * score[i]
                matrix = o_solve + k * k * p
                link = ints[o_child + p]
                if link < 0:
                    row = 0
                    for j in range(n):
                        if not ints[o_in + m * p + j]:
                            continue
                        column = ints[o_columns + c0 + j]
                        for i in range(k):
                            value = 0.0
                            for a in range(r):
                                value += floats[matrix + k * row + a] * residual[a, i]
                            full[i, column] += value / weights[column]
                        row += 1
                    maps[leaf] = full
                    child[q, side] = -1 - leaf
                    leaf += 1
                else:
                    level_of[count] = link
                    for b in range(r - 1):
                        for i in range(k):
                            value = 0.0
                            for a in range(r):
                                value += floats[matrix + k * b + a] * residual[a, i]
                            linear[count, b, i] = value
                    base[count] = full
                    child[q, side] = count
                    count += 1
        node += 1
    first[count] = used
    return first[: count + 1], child[:used], normals[:used], inverse[:used], maps[:leaf]


@_jit
def _tree_rows(
    first: np.ndarray,
    child: np.ndarray,
    normals: np.ndarray,
    root: np.ndarray,
    inverse: np.ndarray,
    maps: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    demands: np.ndarray,
    out: np.ndarray,
    codes: np.ndarray,
    start: int,
    end: int,
) -> int:  # pragma: no cover - compiled
    """:func:`_rows` over the composed tree (:func:`_compose`; ``root`` (k, P0) the root's normals
    transposed). Per block of :data:`TREE_BLOCK` rows: the root's scores of every row, plane by plane
    (the side of h with the sign of h.x wins, as in the tables kernel); then per row the scan of each
    nested node on its way down, the leaf's T = M x, Durham-scaled, clipped and checked."""
    k, count = root.shape
    m = maps.shape[2]
    xs = np.zeros((k, TREE_BLOCK))
    peak, best = np.empty(TREE_BLOCK), np.empty(TREE_BLOCK)
    facet = np.empty(TREE_BLOCK, dtype=np.int64)
    s, thrust = np.empty(TREE_BLOCK), np.empty(m)
    failed = 0
    for block in range(start, end, TREE_BLOCK):
        rows = min(TREE_BLOCK, end - block)
        for r in range(rows):
            largest = 0.0
            for i in range(k):
                largest = max(largest, abs(demands[block + r, i]))
            peak[r] = largest
            scale = 1.0 / largest if largest > 0.0 else 0.0
            for i in range(k):
                xs[i, r] = demands[block + r, i] * scale
        for r in range(TREE_BLOCK):
            best[r] = -np.inf
            facet[r] = 0
        for q in range(count):
            plus, minus = inverse[q, 0], inverse[q, 1]
            h = root[0, q]
            for r in range(TREE_BLOCK):
                s[r] = h * xs[0, r]
            for i in range(1, k):
                h = root[i, q]
                for r in range(TREE_BLOCK):
                    s[r] += h * xs[i, r]
            for r in range(TREE_BLOCK):
                up, down = s[r] * plus, -s[r] * minus
                value = max(up, down)
                side = 2 * q + (1 if down > up else 0)
                better = value > best[r]
                best[r] = value if better else best[r]
                facet[r] = side if better else facet[r]
        for r in range(rows):
            row = block + r
            if peak[r] == 0.0:
                for j in range(m):
                    out[row, j] = 0.0
                codes[row] = OPTIMAL
                continue
            link = child[facet[r] // 2, facet[r] % 2]
            while link >= 0:  # a nested node: scan its planes
                top, chosen = -np.inf, 0
                for q in range(first[link], first[link + 1]):
                    value = 0.0
                    for i in range(k):
                        value += normals[q, i] * xs[i, r]
                    up, down = value * inverse[q, 0], -value * inverse[q, 1]
                    score = max(up, down)
                    side = 2 * q + (1 if down > up else 0)
                    better = score > top
                    top = score if better else top
                    chosen = side if better else chosen
                link = child[chosen // 2, chosen % 2]
            leaf = -1 - link
            t = best[r]
            factor = peak[r] if peak[r] * t <= 1.0 else 1.0 / t
            for j in range(m):
                thrust[j] = 0.0
            for i in range(k):
                xi = xs[i, r]
                for j in range(m):
                    thrust[j] += maps[leaf, i, j] * xi
            safe = 0.0 <= t < np.inf
            for j in range(m):
                value = min(max(thrust[j] * factor, lower[j]), upper[j])
                out[row, j] = value
                safe &= lower[j] <= value <= upper[j]  # NaN fails: the safety net's check, in the kernel
            if safe:
                codes[row] = DIRECTION_PRESERVED if peak[r] * t > 1.0 else OPTIMAL
            else:
                codes[row] = UNSAFE_CODE
                failed += 1
    return failed


# ------------------------------------------------------------------------------------------ the driver

#: Whether large batches are spread over threads (the kernels release the GIL). Measured on the 2-core
#: development machine at load 12-13 (other jobs on both cores): the same CPU time and wall time with
#: and without threads at N = 1e6 (benchmarks.speed), so they cost nothing there; on idle cores they
#: divide the wall time (not measured here). False: every batch on the calling thread.
PARALLEL = True
#: Rows per chunk handed to a thread (and the fewest rows worth a second thread).
CHUNK_ROWS = 65_536
#: The same for rows with weights of their own, which cost about 10x a row of a shared plan (each row's
#: offsets are summed at every level it visits: 1.8 us against 0.16-0.6 us a row on the Heavy, one
#: thread, measured with benchmarks.speed's batches). A choice: chunks of about equal work, so that
#: N = 1e5 such rows are split over the threads as 1e6 shared rows are.
OWN_WEIGHTS_CHUNK_ROWS = CHUNK_ROWS // 16
_POOL: list[ThreadPoolExecutor] = []
_POOL_LOCK = [threading.Lock()]


def _forget_pool() -> None:
    """In a forked child: the parent's pool threads (and the lock's holder) do not exist there."""
    _POOL.clear()
    _POOL_LOCK[0] = threading.Lock()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_pool)


def threads() -> int:
    """Threads for a large batch: the CPUs this process may run on, when :data:`PARALLEL`."""
    return len(os.sched_getaffinity(0)) if PARALLEL and hasattr(os, "sched_getaffinity") else 1


def _pool() -> ThreadPoolExecutor:
    with _POOL_LOCK[0]:
        if not _POOL:
            _POOL.append(ThreadPoolExecutor(threads(), thread_name_prefix="auv-alloc-kernel"))
        return _POOL[0]


def run_rows(kernel: Callable[..., int], arguments: tuple[Any, ...], rows: int, chunk: int = 0) -> int:
    """``kernel(*arguments, first, end)`` over rows 0..rows-1 (either row kernel: :func:`_rows` or
    :func:`_tree_rows`), in chunks of ``chunk`` rows (default :data:`CHUNK_ROWS`) over :func:`threads`
    threads when there are at least two chunks; returns how many rows failed their check. Rows are
    independent and each is computed by the same code into its own row of the outputs, so the answer does
    not depend on the threads."""
    chunk = chunk or CHUNK_ROWS
    if threads() < 2 or rows < 2 * chunk:
        return int(kernel(*arguments, 0, rows))
    starts = range(0, rows, chunk)
    futures = [_pool().submit(kernel, *arguments, a, min(a + chunk, rows)) for a in starts]
    return sum(int(future.result()) for future in futures)


class Tree(NamedTuple):
    """A plan's composed tree (:func:`_compose`) and its root's normals transposed, for :func:`_tree_rows`."""

    first: np.ndarray
    child: np.ndarray
    normals: np.ndarray
    root: np.ndarray
    inverse: np.ndarray
    maps: np.ndarray


@_jit
def _into(
    ints: np.ndarray, floats: np.ndarray, plan: np.ndarray, demand: np.ndarray, out: np.ndarray
) -> float:  # pragma: no cover - compiled
    """One demand (k,) with the plan's offsets and, last, its weights: the thrust into ``out`` (m,), t*
    returned; t* is NaN for a demand with NaN or infinity (the thrust is then zero) and :data:`UNSAFE`
    where the thrust failed its check. Writing into the caller's array spares boxing a new one (measured:
    about a third of a call)."""
    k, m = ints[_K], ints[_M]
    weights = plan[plan.shape[0] - m :].reshape(1, m)
    work, scores = _scratch(ints)
    demands = demand.reshape(1, k)
    return _one(ints, floats, plan, weights, True, demands, out.reshape(1, m), 0, work, scores)


class Compiled:
    """The compiled kernel bound to one structure's packed tables (:func:`pack`)."""

    def __init__(self, tables: FlatTables, support: np.ndarray) -> None:
        self.ints, self.floats = pack(tables, support)
        self.thrusters = tables.thrusters
        self.tree_size = tree_size(tables)
        entries = self.tree_size[2] * tables.dofs * tables.thrusters
        #: Whether a plan of these tables composes its tree for batches (the root is small enough to be
        #: scanned, not walked, and the maps fit :data:`TREE_ENTRIES`).
        self.composes = int(self.ints[_WALK]) == 0 and entries <= TREE_ENTRIES

    def bound(self, plan: np.ndarray) -> Callable[[np.ndarray, np.ndarray], float]:
        """The kernel with the plan's arrays bound (``plan`` with offsets and weights): ``bound(plan)(demand,
        out)`` writes the thrust into ``out`` (m,) and returns t*, NaN for a demand with NaN or infinity,
        :data:`UNSAFE` where the thrust failed its check."""
        return partial(_into, self.ints, self.floats, plan)

    def many(
        self, plan: np.ndarray, weights: np.ndarray, demands: np.ndarray, use_offsets: bool = True
    ) -> tuple[np.ndarray, np.ndarray]:
        """(thrust (N, m), t* (N,)) for rows with weights (N, m) or one (m,) vector, like
        kernel.evaluate_many (``use_offsets`` False: the plan has none, computed per row and level); t*
        is :data:`UNSAFE` where the thrust failed its check."""
        thrust, optimum, _, _ = self._run(plan, weights, demands, use_offsets)
        return thrust, optimum

    def batch(
        self, plan: np.ndarray, weights: np.ndarray, demands: np.ndarray, use_offsets: bool = True
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """(thrust (N, m), codes (N,) int8, failed): as :meth:`many`, with each row's outcome code
        (:data:`OPTIMAL`, :data:`DIRECTION_PRESERVED`, :data:`UNSAFE_CODE` where the thrust failed its
        check) and how many failed. ``demands`` must be finite (checked by the caller)."""
        thrust, _, codes, failed = self._run(plan, weights, demands, use_offsets)
        return thrust, codes, failed

    def _run(
        self, plan: np.ndarray, weights: np.ndarray, demands: np.ndarray, use_offsets: bool
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """(thrust, t*, codes, failed) of :func:`_rows` over every row, spread by :func:`run_rows`."""
        rows = demands.shape[0]
        out, optimum, codes = np.empty((rows, self.thrusters)), np.empty(rows), np.empty(rows, dtype=np.int8)
        w = np.ascontiguousarray(weights, dtype=float).reshape(-1, self.thrusters)
        x = np.ascontiguousarray(demands, dtype=float)
        arguments = (self.ints, self.floats, plan, w, use_offsets, x, out, optimum, codes)
        chunk = OWN_WEIGHTS_CHUNK_ROWS if w.shape[0] > 1 else CHUNK_ROWS
        return out, optimum, codes, run_rows(_rows, arguments, rows, chunk)

    def tree(self, plan: np.ndarray) -> Tree | None:
        """The plan's composed tree (``plan`` with offsets and weights), or None where it does not
        compose (:attr:`composes`)."""
        if not self.composes:
            return None
        first, child, normals, inverse, maps = _compose(self.ints, self.floats, plan, *self.tree_size)
        root = np.ascontiguousarray(normals[first[0] : first[1]].T)
        return Tree(first, child, normals, root, inverse, maps)

    @staticmethod
    def tree_batch(
        tree: Tree, lower: np.ndarray, upper: np.ndarray, demands: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """:meth:`batch` over a composed tree (:meth:`tree`), with the static bounds."""
        rows = demands.shape[0]
        out = np.empty((rows, tree.maps.shape[2]))
        codes = np.empty(rows, dtype=np.int8)
        x = np.ascontiguousarray(demands, dtype=float)
        return out, codes, run_rows(_tree_rows, (*tree, lower, upper, x, out, codes), rows)
