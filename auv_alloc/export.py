"""Put the chosen allocator on the vehicle: C99 of the explicit map, PX4 parameters, an ArduSub-style script.

``flatten(B, bounds, weights)`` is the one function that reads the map: it takes the ``linf`` plan of
these weights and bounds (:func:`allocators.kernel_map.weighted_map`: the layout's weight-independent
:class:`allocators.kernel.FlatTables` and the plan's facet offsets,
:meth:`allocators.kernel.Structure.offsets`) and folds the plan's constants into plain tables, a
:class:`FlatMap`. The C code walks them exactly as :func:`allocators.kernel.evaluate` does, step for step:

1. the demand is scaled to a largest entry of 1 (the map is positively homogeneous), x = tau / peak;
2. at each level (dimension r, n columns; level 0 is the layout, k x m) every plane h gives the two facet
   scores (h . x) / d(+h) and -(h . x) / d(-h) (``INVERSE`` holds 1 / d, 0 for a plane that is no facet of
   the live zonotope); the largest is t (at level 0, t* of Eq. 21 as the attainable set's gauge);
3. the level's out-of-plane thrusters sit at t times their bound (``OUT``: per facet and column, the bound
   the facet's side selects, 0 for in-plane and dead columns); what they deliver, t c_f with c_f the sum
   over them of w_j bound_j v_j, leaves the residual x - t c_f;
4. a plane holding exactly r - 1 columns ends the walk: those thrusters are S (x - t c_f) with
   S = diag(1/w_P) B_P^+ (``SOLVE`` rows, already divided by the weights; ``INSIDE`` their thrusters); any
   other plane descends to the level of its in-plane sub-problem with x = S (x - t c_f), S = Q^T. The
   residual is not formed: ``SHIFT`` holds S c_f per facet, summed once here instead of per call;
5. the thrust is multiplied by the peak where peak t* <= 1, else divided by t* (Durham's
   direction-preserving scaling), and clipped to [lower, upper] against rounding.

Every level of one dimension gets the same number of planes (padding planes score 0 and never win), so
the C code writes each dimension's scoring as a loop of constant trip count over planes stored
contiguously, and the argmax as a tree of integer selects, which compilers emit as conditional moves
(the first facet wins ties, as ``numpy.argmax`` in the reference). The demand's check and the final
scaling and clip are written out with fabs, max and min, so that the branches left are the walk's own
(does the plane end it?), but for one select per level that gcc 12 still makes a branch: on random
demands a mispredicted branch costs about as much as a level's scoring. The top level, which every call
scores, is written out with its normals and offsets as constants; the others' scoring and solve loops
have constant trip counts over tables padded to ``LANES``, which compilers vectorise. No recursion (the
loop over the levels of one path, unrolled by dimension), no allocation, ``static const`` tables in
``double`` or ``float``.
The levels are stored by dimension, and the levels of one dimension have the same numbers of planes
and columns (padding columns write a scratch thrust), so a level's tables are found from its index among
those of its dimension: :attr:`FlatMap.level` keeps each level's starts (r, n, first and end plane,
first column, and the starts of its normals, facet rows, shifts and solves) and the C code has them as
constants. :func:`c_files` writes the header and source; :func:`harness` a test and timing program for them.

``px4_params`` writes a vehicle's geometry as PX4 ``CA_ROTOR*`` parameters (read back by
``plant.frames.px4_airframe``), ``ardusub_lua`` a factor table as calls of ArduPilot's scripting binding
``Motors_6DoF:add_motor(motor, roll, pitch, yaw, throttle, forward, lateral, reversible, order)`` and
``Motors_6DoF:init(m)`` (read back by ``plant.frames.from_ardusub_lua``). That binding
(``libraries/AP_Scripting/generator/description/bindings.desc``, ArduPilot commit
0023afc2aa305f4ce27d69d8cfde20f66fa32470) is built for ArduCopter's 6DoF scripting frame only; ArduSub
exposes no motor-factor binding there, so on ArduSub the same table goes into ``SUB_FRAME_CUSTOM`` of
``AP_Motors6DOF::setup_motors`` (a source change). The script's header says so.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

import allocators
from allocators import kernel, kernel_map
from plant.frames import ARDUSUB_AXES, PROJECT_AXES
from plant.thruster_set import ThrusterSet

Precision = Literal["double", "float"]
#: Fields of a row of :attr:`FlatMap.level`: r, n, first plane, end plane, first column, then the starts
#: of the level's normals, facet rows (OUT), shifts and solves in their flat arrays.
LEVEL_FIELDS = ("r", "n", "p0", "p1", "c0", "normal", "out", "shift", "solve")
#: Entries of the top level's unit normals at most this large in magnitude are rounding residue of a
#: zero (the Heavy's normals have 37 of about 1e-17 where the layout's symmetry puts a 0): the written
#: out scoring leaves them out, which moves a score by at most this times |x|_1 <= k (x = tau / peak).
ZERO = 1e-15


class ExportError(ValueError):
    """A vehicle or allocator that cannot be exported in the asked format; the message says why."""


@dataclass(frozen=True, eq=False)
class FlatMap:
    """The exact map of one vehicle, weights and bounds as the C code's tables (module docstring).

    Attributes
    ----------
    level : (L, 9) int
        Per level the fields :data:`LEVEL_FIELDS`.
    column : (C,) int
        The thruster of each level column (m for a padding column).
    normal : (sum of r over planes,) float
        The unit normals h in their level's coordinates, per level r rows over its planes (row i: the
        i-th entries of its planes' normals), so the scoring loops run over contiguous planes.
    inverse : (2P,) float
        Per level two rows over its planes: 1 / d(+h), then -1 / d(-h) (negated, so that each facet
        score is one product, s times it), 0 where the plane is no facet of the live zonotope, inf where
        d = 0 (which happens only below such planes).
    out : (sum of 2n over planes,) float
        Per facet (2 per plane) and level column: the out-of-plane thrust per unit t.
    shift : (sum of 2 R over planes,) float
        Per facet: S c_f, the plane's solve of what the out-of-plane thrusters deliver per unit t (R: the
        r - 1 rows of the solve rounded up to a multiple of ``LANES``, the padding 0).
    child : (P,) int
        The number of the level of the in-plane sub-problem (>= 0; levels are numbered by dimension),
        or -(first entry of ``inside`` + 1) for a plane of exactly r - 1 columns, where a call ends.
    solve : (sum of R r over planes,) float
        Per plane, (r - 1) x r: diag(1/w_P) B_P^+ (child < 0) or Q^T (child >= 0), by columns of R (the
        rows padded with 0), so that the product's loop over rows runs over contiguous entries.
    inside : (I,) int
        The thrusters of the rows of the ending planes' solves.
    lower, upper : (m,) float
        The bounds.
    """

    level: np.ndarray
    column: np.ndarray
    normal: np.ndarray
    inverse: np.ndarray
    out: np.ndarray
    shift: np.ndarray
    child: np.ndarray
    solve: np.ndarray
    inside: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    dofs: int

    @property
    def thrusters(self) -> int:
        return int(self.lower.shape[0])

    def _field(self, level: int, name: str) -> int:
        return int(self.level[level, LEVEL_FIELDS.index(name)])

    def scores(self, demand: np.ndarray) -> np.ndarray:
        """The 2 P_0 facet scores of level 0 for ``demand`` (k,), what the C code computes first; their
        largest is t* (the map is homogeneous, so the demand need not be scaled for this)."""
        r, p0, p1, start = (self._field(0, name) for name in ("r", "p0", "p1", "normal"))
        s = demand @ self.normal[start : start + (p1 - p0) * r].reshape(r, -1)
        return (s * self.inverse[2 * p0 : 2 * p1].reshape(2, -1)).T.ravel()

    def level_operations(self, level: int) -> np.ndarray:
        """[multiplications, additions, comparisons, divisions] of one level, as the C code counts them."""
        r, n, p0, p1 = (self._field(level, name) for name in ("r", "n", "p0", "p1"))
        planes = p1 - p0
        # per plane a dot product of r entries (at the top level, of its nonzero ones), its two scores and
        # the larger of them; the argmax: a tree of planes - 1 comparisons (or, beyond UNROLL_PLANES, a
        # loop of as many) and the side of the winner; the facet's n out-of-plane thrusts; the
        # (r - 1) x r solve of x (its rows padded to R) and its shift t S c_f
        # (the in-plane thrusts where the plane ends the walk, else the coordinates of the level below)
        comparisons = planes + (planes - 1) + 1
        terms = np.full(planes, r)
        if level == 0:  # written out with its nonzero terms only (_scores_written_out)
            terms = (np.abs(self.normal[: r * planes].reshape(r, planes)) > ZERO).sum(axis=0)
        rows = _rows(r)  # the solve's loop runs over its padded rows
        multiplications = int(terms.sum()) + 2 * planes + n + rows * (r + 1)
        additions = int(np.maximum(terms - 1, 0).sum()) + rows * r
        return np.array([multiplications, additions, comparisons, 0])

    def worst_path(self) -> tuple[np.ndarray, int, int]:
        """(operations, levels, planes) of the costliest path through the levels (most operations of the
        four kinds together), the number of levels on it and the planes scored along it."""
        count = self.level.shape[0]
        most = [np.zeros(4, dtype=int)] * count
        depth, planes = [0] * count, [0] * count
        for level in range(count - 1, -1, -1):  # children are numbered after their parents
            p0, p1 = self._field(level, "p0"), self._field(level, "p1")
            below = [int(c) for c in self.child[p0:p1] if c >= 0]
            deepest = max(below, key=lambda c: int(most[c].sum())) if below else None
            own = self.level_operations(level)
            most[level] = own + (most[deepest] if deepest is not None else 0)
            depth[level] = 1 + (depth[deepest] if deepest is not None else 0)
            planes[level] = p1 - p0 + (planes[deepest] if deepest is not None else 0)
        return most[0], depth[0], planes[0]

    def operations(self) -> dict[str, int]:
        """Worst-case arithmetic of one call: multiplications, additions, comparisons and divisions.

        Besides the levels (:meth:`level_operations`): 2k comparisons (k finite, k - 1 for the peak,
        peak == 0) and k divisions to check and scale the demand, and the final peak t*, 1 / t*, the lesser
        of it and the peak, the m scalings and 2m clip comparisons.
        """
        k, m = self.dofs, self.thrusters
        levels = self.worst_path()[0]
        total = levels + np.array([1 + m, 0, 2 * k + 1 + 2 * m, k + 1])
        return dict(
            zip(("multiplications", "additions", "comparisons", "divisions"), map(int, total), strict=True)
        )

    def table_bytes(self, precision: Precision) -> int:
        """The size of the map's data, reals of ``precision`` and 32-bit integers: the generated tables
        and the top level's normals and offsets, which the code holds as constants."""
        real = 8 if precision == "double" else 4
        reals = sum(a.size for a in (self.normal, self.inverse, self.out, self.shift, self.solve))
        integers = sum(a.size for a in (self.column, self.child, self.inside))  # the level rows: code
        return real * (reals + 2 * self.thrusters) + 4 * integers


#: The planes of a level are padded to a multiple of this: two doubles fill an SSE2 or NEON register.
LANES = 2


def _plan_map(
    effectiveness: np.ndarray, bounds: tuple[object, object] | None, weights: np.ndarray | None
) -> kernel_map.TableMap:
    """The ``linf`` plan's map of these inputs (validated by the allocator), where the tables apply."""
    allocator = allocators.create("linf", effectiveness, **({} if bounds is None else {"bounds": bounds}))
    plan = allocator.prepare(weights)
    table_map = plan.exact_map
    if isinstance(table_map, kernel_map.TableMap):
        return table_map
    if kernel.structure(allocator.effectiveness, allocator.lower, allocator.upper) is None:
        raise ExportError(
            "this layout has no flat tables (more than allocators.kernel.MAX_PLANES planes, or its columns "
            "do not span its rows): each call is an LP, which has no table to export"
        )
    raise ExportError(
        "with these weights the live thrusters lose a DOF (allocators.kernel.Structure.valid gives no "
        "facets): the exported tables do not apply; export the healthy map or weights that keep every DOF"
    )


def flatten(
    effectiveness: np.ndarray, bounds: tuple[object, object] | None = None, weights: np.ndarray | None = None
) -> FlatMap:
    """The tables (module docstring) of the exact map of B (k x m), bounds and weights (default healthy).

    The one function that reads the map: the layout's :class:`allocators.kernel.FlatTables` and the
    offsets of the ``linf`` plan of these weights (dead thrusters as the plan has them).

    Raises
    ------
    ExportError
        For a layout without tables (beyond ``allocators.kernel.MAX_PLANES`` planes, each call is an LP) or
        weights whose live thrusters lose a DOF.
    """
    table_map = _plan_map(effectiveness, bounds, weights)
    t = table_map.structure.tables
    w, lower, upper = table_map.weights, table_map.lower, table_map.upper
    with np.errstate(divide="ignore"):
        inverse = 1.0 / table_map.offsets  # 0 where the plane is no facet (offset inf)
    rows: list[list[int]] = []
    parts: dict[str, list[np.ndarray]] = {
        name: [] for name in ("column", "normal", "inverse", "out", "shift", "child", "solve", "inside")
    }
    sizes = dict.fromkeys(parts, 0)
    # Every level of dimension r gets as many planes and columns as the largest of them (padding planes
    # score 0, so they never win: a real plane scores max(+-s / d) >= 0 and ties go to the first; padding
    # columns write thrust m, a scratch entry), and the levels are stored by dimension, so that the C code
    # finds a level's tables from its index among those of its dimension and writes its loops out; the
    # planes are padded to a multiple of LANES, so that compilers vectorise the scoring loops whole.
    dims = t.level_dim
    counts, widths = np.diff(t.level_planes, axis=1).ravel(), np.diff(t.level_columns, axis=1).ravel()
    most = {int(r): -(-int(counts[dims == r].max()) // LANES) * LANES for r in np.unique(dims)}
    wide = {int(r): int(widths[dims == r].max()) for r in np.unique(dims)}
    order = sorted(range(t.levels), key=lambda level: (-int(dims[level]), level))
    number = {level: index for index, level in enumerate(order)}
    for level in order:
        r = int(t.level_dim[level])
        p0, p1 = (int(v) for v in t.level_planes[level])
        c0, c1 = (int(v) for v in t.level_columns[level])
        n, extra, spare = c1 - c0, most[r] - (p1 - p0), wide[r] - (c1 - c0)
        columns, vectors = t.columns[c0:c1], t.vectors[c0:c1, :r]
        wl = w[columns]
        rows.append([r, wide[r], sizes["child"], sizes["child"] + most[r], sizes["column"], sizes["normal"]])
        rows[-1] += [sizes["out"], sizes["shift"], sizes["solve"]]
        inside = t.in_plane[p0:p1, :n]
        signs = np.array([1.0, -1.0])[None, :, None]
        projection = t.projection[p0:p1, None, :n] * signs  # (planes, 2, n): facets +h and -h
        bound = np.where(projection > 0.0, upper[columns], lower[columns])
        out = np.where(~inside[:, None, :] & (wl > 0.0), bound, 0.0)
        solve = t.solve[p0:p1, : r - 1, :r].copy()
        child = np.array([number[int(c)] if c >= 0 else -1 for c in t.child[p0:p1]], dtype=np.int64)
        for p in range(p1 - p0):
            if child[p] >= 0:
                continue
            own = np.flatnonzero(inside[p])  # exactly r - 1 in-plane columns
            live = wl[own] > 0.0  # a dead one only in a plane that is no facet: never chosen
            solve[p, live] /= wl[own][live, None]
            solve[p, ~live] = 0.0
            child[p] = -(sizes["inside"] + 1)
            parts["inside"].append(columns[own])
            sizes["inside"] += own.size
        shift = np.einsum("pqj,psj->psq", solve, (out * wl) @ vectors)  # S c_f (step 3 folded into 4)
        blocks = {
            "column": np.r_[columns, np.full(spare, w.size)],
            "normal": t.normal[p0:p1, :r],
            "inverse": inverse[p0:p1] * np.array([1.0, -1.0]),
            "out": np.concatenate([out, np.zeros((*out.shape[:2], spare))], axis=2),
            "shift": _padded(shift, 2),
            "child": np.r_[child, np.full(extra, child[0])],
            "solve": _padded(solve.transpose(0, 2, 1), 2),
        }
        for name, block in blocks.items():
            if name not in ("child", "column"):
                block = np.concatenate([block, np.zeros((extra, *block.shape[1:]))])
            if name in ("normal", "inverse"):  # by coordinate (side), each a row over the level's planes
                block = block.T
            parts[name].append(block.ravel())
            sizes[name] += block.size
    flat = {name: np.concatenate(blocks) if blocks else np.zeros(0) for name, blocks in parts.items()}
    return FlatMap(
        level=np.array(rows, dtype=np.int64),
        column=flat["column"].astype(np.int64),
        normal=flat["normal"],
        inverse=flat["inverse"],
        out=flat["out"],
        shift=flat["shift"],
        child=flat["child"].astype(np.int64),
        solve=flat["solve"],
        inside=flat["inside"].astype(np.int64),
        lower=np.array(lower, dtype=float),
        upper=np.array(upper, dtype=float),
        dofs=t.dofs,
    )


def _padded(block: np.ndarray, axis: int) -> np.ndarray:
    """``block`` with zeros appended along ``axis`` to a multiple of ``LANES`` entries."""
    extra = -block.shape[axis] % LANES
    widths = [(0, 0)] * block.ndim
    widths[axis] = (0, extra)
    return np.pad(block, widths)


def _rows(r: int) -> int:
    """R: the r - 1 rows of a level's solve, rounded up to a multiple of ``LANES``."""
    return -(-(r - 1) // LANES) * LANES


def _integers(values: np.ndarray) -> str:
    return ", ".join(map(str, np.asarray(values).ravel().tolist()))


def _number(value: float, precision: Precision) -> str:
    """A C literal of ``value`` with round-trip exact digits (math.h's HUGE_VAL for an infinity: the
    inverse offset of a plane of zero offset, one only below planes that are no facet, never reached)."""
    if np.isinf(value):
        return ("-" if value < 0 else "") + ("HUGE_VAL" if precision == "double" else "HUGE_VALF")
    if precision == "double":
        return f"{value:.17e}"
    return f"{float(np.float32(value)):.9e}f"


def _numbers(values: np.ndarray, precision: Precision) -> str:
    """A C initialiser of ``values`` (flattened)."""
    return ", ".join(_number(v, precision) for v in np.asarray(values, dtype=float).ravel().tolist())


def _table(kind: str, name: str, values: np.ndarray, precision: Precision) -> str:
    """``static const kind NAME[size] = {...};`` (one 0 entry where ``values`` is empty: C has no
    zero-length arrays; such a table is then never read)."""
    flat = np.asarray(values).ravel()
    if flat.size == 0:
        flat = np.zeros(1, dtype=flat.dtype)
    body = _integers(flat) if kind == "int" else _numbers(flat, precision)
    return f"static const {kind} {name}[{flat.size}] = {{{body}}};"


def _sum(terms: list[str]) -> str:
    """The sum of ``terms`` as a balanced tree (a short chain of dependent additions)."""
    if not terms:
        return "0"
    while len(terms) > 1:
        terms = [
            f"({' + '.join(terms[i : i + 2])})" if i + 1 < len(terms) else terms[i]
            for i in range(0, len(terms), 2)
        ]
    return terms[0][1:-1] if terms[0].startswith("(") else terms[0]


#: Dimensions with at most this many planes per level get their scoring written out (and the argmax as a
#: tree of selects); larger ones loop over their planes.
UNROLL_PLANES = 64


def _argmax(real: str, planes: int, scores: list[str]) -> list[str]:
    """C lines that set t (the largest facet score) and f (its facet, the first where equal) from
    ``scores``, lines that write each plane's dot product s[p] and its larger score v[p]
    (:func:`_scores_in_loop`, :func:`_scores_written_out`); the first largest score is found by
    :func:`_first_largest`, or by a loop beyond ``UNROLL_PLANES`` planes."""
    lines = [f"{real} s[{planes}], v[{planes}];", *scores]
    if planes > UNROLL_PLANES:
        lines += [
            "best = 0;",
            f"for (int p = 1; p < {planes}; ++p) best = v[p] > v[best] ? p : best;",
            "t = v[best];",
        ]
    else:
        lines += _first_largest(real, [str(p) for p in range(planes)])
    return [*lines, "f = 2 * best + (s[best] < 0); /* the side that scores t */"]


def _scores_in_loop(real: str, planes: int, r: int) -> list[str]:
    """C lines scoring a level's planes from its tables ``normal`` and ``inverse``: a loop over the
    planes (the tables are rows over them, so it is one a compiler vectorises)."""
    dot = _sum([f"normal[{i * planes} + p] * x[{i}]" for i in range(r)])
    return [
        f"for (int p = 0; p < {planes}; ++p) {{",
        f"    const {real} dot = {dot};",
        f"    const {real} plus = dot * inverse[p], minus = dot * inverse[{planes} + p];",
        "    s[p] = dot;",
        "    v[p] = minus > plus ? minus : plus;",
        "}",
    ]


def _scores_written_out(normal: np.ndarray, inverse: np.ndarray, precision: Precision) -> list[str]:
    """C lines scoring the top level's planes with its normals (planes, k) and inverse offsets
    (planes, 2) as constants in the code, one statement per plane with its nonzero terms only (the
    level every call scores, so its tables need no loads; ``ZERO``)."""
    lines = []
    for p, (h, (plus, minus)) in enumerate(zip(normal, inverse, strict=True)):
        terms = [f"{_number(c, precision)} * x[{i}]" for i, c in enumerate(h) if abs(c) > ZERO]
        lines += [
            f"s[{p}] = {_sum(terms)};",
            f"v[{p}] = s[{p}] * {_number(minus, precision)} > s[{p}] * {_number(plus, precision)}"
            f" ? s[{p}] * {_number(minus, precision)} : s[{p}] * {_number(plus, precision)};",
        ]
    return lines


def _first_largest(real: str, names: list[str]) -> list[str]:
    """C lines setting ``best`` to the first plane of the largest score v[p] (numpy.argmax's) and t to
    that score, by a tree of selects over neighbours, each taking the right one only where it is
    strictly larger, so that every subtree keeps its first largest.

    The tree compares the scores' bit patterns as integers: a score is max(plus, minus) >= 0 (or -0
    where it is zero, which never wins: a nonzero demand scores above 0 on some facet), and non-negative
    IEEE 754 numbers order as their bits do, so the order is the same. Compilers emit a pair of integer
    selects on one comparison as conditional moves (of floating selects they make branches, which
    random demands mispredict); gcc 12 still makes one merge per level a branch."""
    bits = "int64_t" if real == "double" else "int32_t"
    score = {name: f"bits[{name}]" for name in names}
    plane = {name: name for name in names}
    lines = [f"{bits} bits[{len(names)}];", "memcpy(bits, v, sizeof bits);"]
    while len(names) > 1:
        merged = [f"{a}_{b}" for a, b in zip(names[0::2], names[1::2], strict=False)]
        for v, a, b in zip(merged, names[0::2], names[1::2], strict=False):
            if len(names) > 2:  # the root's score is not needed: t is read back at its plane
                lines.append(f"const {bits} b{v} = {score[b]} > {score[a]} ? {score[b]} : {score[a]};")
            lines.append(f"const int p{v} = {score[b]} > {score[a]} ? {plane[b]} : {plane[a]};")
            score[v], plane[v] = f"b{v}", f"p{v}"
        names = merged + ([names[-1]] if len(names) % 2 else [])
    return [*lines, f"best = {plane[names[0]]};", "t = v[best];"]


def _dimension_block(
    rows: np.ndarray,
    first: int,
    below: int | None,
    precision: Precision,
    constants: tuple[np.ndarray, np.ndarray] | None = None,
) -> str:
    """The C of the levels of one dimension (module docstring, steps 2-4): ``rows`` their level rows
    (uniform strides), ``first`` the number of the first of them, ``below`` that of the first level of
    the dimension below (the number a child link is counted from; None for the lowest dimension, whose
    planes all end the walk); ``constants`` the top level's normals and inverse offsets, scored as
    constants in the code (:func:`_scores_written_out`).

    A level of dimension r descends to one of dimension r - 1, so the walk is these blocks for r = k,
    k - 1, ... in sequence (the loop over the levels of a path, unrolled by dimension), each leaving the
    ``do {} while (0)`` around them by ``break`` where its plane ends the walk. ``level`` is the index of
    the level among those of its dimension. The (r - 1) x r solve of the winning plane,
    y = S (x - t c_f), is the same product whether the plane ends the walk (S = diag(1/w_P) B_P^+, y the
    in-plane thrusts) or descends (S = Q^T, y the sub-problem's coordinates), so it is computed before
    the walk's branch: a mispredicted branch then discards no arithmetic."""
    r, n, p0, p1, c0, normal, out, shift, solve = (int(v) for v in rows[0])
    planes, top, real = p1 - p0, first == 0, precision
    rows_ = _rows(r)
    strides = np.array([0, 0, planes, planes, n, planes * r, 2 * planes * n, 2 * planes * rows_])
    strides = np.r_[strides, planes * rows_ * r]
    assert np.array_equal(rows, rows[0] + np.arange(len(rows))[:, None] * strides), "uniform levels"
    pad = " " * 12
    if constants is None:
        scores = _scores_in_loop(real, planes, r)
    else:
        scores = _scores_written_out(*constants, precision)
    scoring = "\n".join(pad + line for line in _argmax(real, planes, scores))
    # the top level has every thruster as its columns, in order: it writes each value (none is left
    # unwritten on any path, so value needs no zeroing), at constant places
    writes = " ".join(f"value[{i if top else f'column[{i}]'}] = t * out[{i}];" for i in range(n))
    row = _sum([f"solve[{i * rows_} + q] * x[{i}]" for i in range(r)])
    product = (
        f"\n{pad}    {real} y[{rows_}];"
        f"\n{pad}    for (int q = 0; q < {rows_}; ++q) y[q] = {row} - t * shift[q];"
    )
    ending = "\n".join(f"{pad}    value[inside[{q}]] = y[{q}];" for q in range(r - 1))
    if r == 1:
        tail = ""
    elif below is None:
        tail = f"""
{pad}{{ /* every plane here has r - 1 thrusters: diag(1/w) B_P^+ (x - t c_f) */{product}
{pad}    const int *inside = INSIDE + (-link - 1);
{ending}
{pad}}}"""
    else:
        descent = "".join(f"\n{pad}    x[{q}] = y[{q}];" for q in range(r - 1))
        tail = f"""
{pad}{{ /* y = S (x - t c_f): the plane's r - 1 thrusters, or the sub-problem's coordinates */{product}
{pad}    if (link < 0) {{ /* the plane's r - 1 thrusters: diag(1/w) B_P^+ (x - t c_f); the walk ends */
{pad}        const int *inside = INSIDE + (-link - 1);
{textwrap.indent(ending, "    ")}
{pad}        break;
{pad}    }}{descent}
{pad}}}
{pad}level = link - {below};"""
    if r > 1:
        tail = f"""
{pad}shift = SHIFT + {shift} + {2 * planes * rows_} * level + f * {rows_}; /* S c_f: what they deliver */
{pad}solve = SOLVE + {solve} + {planes * rows_ * r} * level + (f / 2) * {rows_ * r};
{pad}link = CHILD[{p0} + {planes} * level + f / 2];{tail}"""
    declarations = f"\n{pad}int link;" if r > 1 else ""
    tables = (
        ""
        if top
        else f"\n{pad}const int *column = COLUMN + {c0} + {n} * level;"
        f"\n{pad}const {real} *normal = NORMAL + {normal} + {planes * r} * level;"
        f"\n{pad}const {real} *inverse = INVERSE + {2 * p0} + {2 * planes} * level;"
    )
    return f"""        {{ /* the levels of dimension {r} (numbers {first}..): {planes} planes, {n} columns */
            /* level {first} + level */{tables}
            const {real} *out = OUT + {out} + {2 * planes * n} * level;{declarations}
            {real} t;
            int best, f;
            {{ /* the facet scores +-(h . x) / d(+-h): t the largest, f its facet */
{scoring}
            }}{_scaling(real) if top else ""}
            out += f * {n}; /* out-of-plane thrusters at t times their bound */
            {writes}{tail}
        }}"""


def _scaling(real: str) -> str:
    """C lines of the top level setting t* and the factor of the thrust: peak where t* <= 1, else 1 / t*,
    the lesser (Durham's scaling beyond the attainable set). Written where t* is known, so that the
    division runs alongside the levels below rather than after them."""
    pad = " " * 12
    return (
        f"\n{pad}optimum = peak * t;"
        f"\n{pad}{{ /* the factor of the thrust: peak where t* <= 1, else 1 / t*, the lesser (Durham) */"
        f"\n{pad}    const {real} beyond = 1 / t;"
        f"\n{pad}    factor = beyond < peak ? beyond : peak;"
        f"\n{pad}}}"
    )


def _check(real: str, k: int) -> str:
    """C lines setting ``peak`` to the demand's largest magnitude and ``finite`` to whether every entry is
    finite, written out without branches (fabs, max and integer ands)."""
    fabs, largest = ("fabs" if real == "double" else "fabsf"), f"{real.upper()}_LARGEST"
    lines = [f"    const {real} size{i} = {fabs}(demand[{i}]);" for i in range(k)]
    lines += ["    peak = size0;"] + [f"    peak = size{i} > peak ? size{i} : peak;" for i in range(1, k)]
    finite = " & ".join(f"(size{i} <= {largest})" for i in range(k))  # 0 for NaN or infinity
    return "\n".join(["    {", *lines, f"    finite = {finite};", "    }"])


def _normalised(real: str, k: int) -> str:
    """C lines setting x to the demand scaled to a largest entry of 1 (the map is positively
    homogeneous): one division, then k multiplications by its result."""
    lines = [f"    const {real} scale = 1 / peak;"] + [f"    x[{i}] = demand[{i}] * scale;" for i in range(k)]
    return "\n".join(["    {", *lines, "    }"])


def _clipped(real: str, m: int) -> str:
    """C lines writing the thrust: each value times the factor, clipped to [LOWER, UPPER] with min and max
    (no branches; a loop of constant trip count, which compilers vectorise)."""
    return f"""    for (i = 0; i < {m}; ++i) {{
        const {real} scaled = value[i] * factor;
        const {real} low = scaled > UPPER[i] ? UPPER[i] : scaled;
        thrust[i] = low < LOWER[i] ? LOWER[i] : low;
    }}"""


def c_files(flat: FlatMap, prefix: str, precision: Precision = "double") -> dict[str, str]:
    """``{prefix}.h`` and ``{prefix}.c``: ``real {prefix}_thrust(const real demand[k], real thrust[m])``,
    returning t* (peak t* > 1: the demand is beyond the attainable set and was scaled), or -1 with zero
    thrust for a demand holding NaN or infinity."""
    if not prefix.isidentifier():
        raise ExportError(f"the C prefix must be an identifier, got {prefix!r}")
    real, k, m = precision, flat.dofs, flat.thrusters
    upper_name = prefix.upper()
    ops = flat.operations()
    _, depth, planes = flat.worst_path()
    largest = "DBL_MAX" if precision == "double" else "FLT_MAX"
    header = f"""/* {prefix}: the exact minimum-utilisation allocation (auv-alloc export), {real} precision.
 * thrust = argmin max_i max(T_i / upper_i, T_i / lower_i) s.t. B diag(w) T = demand (direction-preserved
 * beyond the attainable set), as an explicit piecewise-linear map over nested facet levels.
 * No allocation, no recursion. Worst case per call ({depth} levels, {planes} planes scored):
 * {ops["multiplications"]} multiplications, {ops["additions"]} additions, {ops["comparisons"]} comparisons,
 * {ops["divisions"]} divisions; tables {flat.table_bytes(precision)} bytes. */
#ifndef {upper_name}_H
#define {upper_name}_H

#define {upper_name}_DOFS {k}
#define {upper_name}_THRUSTERS {m}

/* Writes the thrust (m) for the demand (k); returns t*, the demand's utilisation (> 1: beyond the
 * attainable set, the thrust is the largest attainable multiple of the demand), or -1 for a demand with
 * NaN or infinity (thrust then zero). */
{real} {prefix}_thrust(const {real} demand[{k}], {real} thrust[{m}]);

#endif
"""
    dims = flat.level[:, 0]
    # the top level's normals and offsets are constants in the code and its columns every thruster in
    # order, so a single level reads no columns, normals or offsets from tables
    nested = len(np.unique(dims)) > 1
    assert np.array_equal(flat.column[: flat.level[0, 1]], np.arange(m)), "the top level has every column"
    tables = "\n".join(
        [
            *(
                [
                    _table("int", "COLUMN", flat.column, precision),
                    _table(real, "NORMAL", flat.normal, precision),
                    _table(real, "INVERSE", flat.inverse, precision),
                ]
                if nested
                else []
            ),
            _table(real, "OUT", flat.out, precision),
            _table(real, "SHIFT", flat.shift, precision),
            _table("int", "CHILD", flat.child, precision),
            _table(real, "SOLVE", flat.solve, precision),
            _table("int", "INSIDE", flat.inside, precision),
            _table(real, "LOWER", flat.lower, precision),
            _table(real, "UPPER", flat.upper, precision),
        ]
    )
    starts = {
        int(r): int(np.flatnonzero(dims == r)[0]) for r in np.unique(dims)
    }  # levels stored by dimension
    planes = flat.level[0, 3] - flat.level[0, 2]
    constants = (
        flat.normal[: k * planes].reshape(k, planes).T,
        flat.inverse[: 2 * planes].reshape(2, planes).T,
    )
    blocks = "\n".join(
        _dimension_block(
            flat.level[dims == r], starts[r], starts.get(r - 1), precision, constants if r == k else None
        )
        for r in sorted(starts, reverse=True)
    )

    source = f"""/* {prefix}: generated by auv-alloc export; see {prefix}.h. C99.
 * The walk of allocators.kernel.evaluate, one block per level dimension; the levels of a dimension have
 * the same numbers of planes and columns, so their tables are found from the level's index among them.
 * Facet f of a level is 2 p + side (side 1: -h). */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "{prefix}.h"

#define {real.upper()}_LARGEST {largest}

{tables}

{real} {prefix}_thrust(const {real} demand[{k}], {real} thrust[{m}])
{{
    {real} x[{k}], value[{m + 1}], peak, optimum, factor; /* value[{m}]: padding columns */
    const {real} *solve, *shift;
    int level = 0, i, finite;
{_check(real, k)}
    if (!finite) {{ /* NaN or infinity */
        for (i = 0; i < {m}; ++i) thrust[i] = 0;
        return -1;
    }}
    if (peak == 0) {{
        for (i = 0; i < {m}; ++i) thrust[i] = 0;
        return 0;
    }}
{_normalised(real, k)}
    do {{
{blocks}
    }} while (0);
{_clipped(real, m)}
    return optimum;
}}
"""
    return {f"{prefix}.h": header, f"{prefix}.c": source}


def harness(prefix: str, flat: FlatMap, precision: Precision = "double") -> str:
    """``{prefix}_harness.c``: ``eval IN OUT`` maps float64 demands (N x k, raw) to float64 thrusts;
    ``time IN REPEATS`` prints the mean CPU nanoseconds per call (the process's CPU clock, so time the
    process spends preempted on a shared machine is not counted) over REPEATS passes over IN."""
    real, k, m = precision, flat.dofs, flat.thrusters
    # timed: the call on the demand as a control loop has it (in place for double, converted for float)
    timed_call = (
        f"{prefix}_thrust(demands + n * {k}, thrust);"
        if precision == "double"
        else f"for (j = 0; j < {k}; ++j) tau[j] = ({real})demands[n * {k} + j];\n"
        f"                {prefix}_thrust(tau, thrust);"
    )
    return f"""/* Test and timing harness of {prefix} (auv-alloc export). C99 + POSIX clock_gettime. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "{prefix}.h"

static double *load(const char *path, long *rows)
{{
    FILE *f = fopen(path, "rb");
    long bytes;
    double *data;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    bytes = ftell(f);
    fseek(f, 0, SEEK_SET);
    *rows = bytes / (long)(sizeof(double) * {k});
    data = malloc((size_t)bytes);
    if (!data || fread(data, sizeof(double), (size_t)(*rows * {k}), f) != (size_t)(*rows * {k})) {{
        fclose(f);
        free(data);
        return NULL;
    }}
    fclose(f);
    return data;
}}

int main(int argc, char **argv)
{{
    long rows, n, repeat, repeats;
    int j;
    double *demands;
    {real} tau[{k}], thrust[{m}];
    if (argc != 4) {{ fprintf(stderr, "usage: %s eval IN OUT | time IN REPEATS\\n", argv[0]); return 2; }}
    demands = load(argv[2], &rows);
    if (!demands) {{ fprintf(stderr, "cannot read %s\\n", argv[2]); return 2; }}
    if (strcmp(argv[1], "eval") == 0) {{
        FILE *out = fopen(argv[3], "wb");
        if (!out) return 2;
        for (n = 0; n < rows; ++n) {{
            double row[{m}];
            for (j = 0; j < {k}; ++j) tau[j] = ({real})demands[n * {k} + j];
            {prefix}_thrust(tau, thrust);
            for (j = 0; j < {m}; ++j) row[j] = (double)thrust[j];
            fwrite(row, sizeof(double), {m}, out);
        }}
        fclose(out);
    }} else {{
        struct timespec start, stop;
        volatile {real} sink = 0;
        repeats = atol(argv[3]);
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &start);
        for (repeat = 0; repeat < repeats; ++repeat)
            for (n = 0; n < rows; ++n) {{
                {timed_call}
                sink += thrust[0];
            }}
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &stop);
        printf("%.3f\\n", ((stop.tv_sec - start.tv_sec) * 1e9 + (stop.tv_nsec - start.tv_nsec))
               / ((double)rows * (double)repeats));
    }}
    free(demands);
    return 0;
}}
"""


def px4_params(thrusters: ThrusterSet, name: str) -> str:
    """A vehicle's rotors as PX4 ``CA_ROTOR*`` parameters (``param set-default`` lines of an airframe).

    CT is the thrusters' forward maximum: PX4 rotors are symmetric, so a weaker reverse (the T200's) is
    not expressed; CA_R_REV marks every rotor reversible.
    """
    count = thrusters.count
    if count > 16:
        raise ExportError(f"PX4 takes at most 16 rotors, {name} has {count}")
    model = thrusters.model
    note = f"# CT = {model.forward_max:g} N, the thrusters' maximum, both ways."
    if model.reverse_max != model.forward_max:
        note = (
            f"# CT = {model.forward_max:g} N, the forward maximum; PX4's rotors are symmetric, so the "
            f"reverse maximum ({model.reverse_max:g} N) is not expressed."
        )
    lines = [
        f"# {name}: PX4 control-allocation geometry written by auv-alloc export (airframe-file syntax).",
        note,
        f"param set-default CA_ROTOR_COUNT {count}",
        f"param set-default CA_R_REV {2**count - 1}",
    ]
    assert thrusters.moment_ratios is not None
    for i in range(count):
        values = dict(zip(("PX", "PY", "PZ"), thrusters.positions[i].tolist(), strict=True)) | dict(
            zip(("AX", "AY", "AZ"), thrusters.directions[i].tolist(), strict=True)
        )
        values |= {"KM": float(thrusters.moment_ratios[i]), "CT": float(model.forward_max)}
        lines += [f"param set-default CA_ROTOR{i}_{key} {value:.17g}" for key, value in values.items()]
    return "\n".join(lines) + "\n"


def ardusub_factors(table: np.ndarray, axes: tuple[str, ...]) -> np.ndarray:
    """A factor table (m x k, columns ``axes`` from X, Y, Z, K, M, N) in ArduSub's columns (m x 6):
    roll = K, pitch = M, yaw = N, throttle = -Z, forward = X, lateral = Y (``plant.frames``)."""
    source = {"roll": "K", "pitch": "M", "yaw": "N", "throttle": "Z", "forward": "X", "lateral": "Y"}
    out = np.zeros((table.shape[0], len(ARDUSUB_AXES)))
    for column, command in enumerate(ARDUSUB_AXES):
        axis = source[command]
        if axis in axes:
            out[:, column] = (-1.0 if command == "throttle" else 1.0) * table[:, axes.index(axis)]
    assert set(axes) <= set(PROJECT_AXES)
    return out


def ardusub_lua(factors: np.ndarray, name: str) -> str:
    """ArduPilot's scripting calls for an ArduSub factor table (m x 6, :data:`ARDUSUB_AXES` columns)."""
    m = factors.shape[0]
    lines = [
        f"-- {name}: motor factors written by auv-alloc export.",
        "-- Columns: roll, pitch, yaw, throttle, forward, lateral (ArduSub's add_motor_raw_6dof order).",
        "-- ArduPilot's Motors_6DoF scripting binding is built for ArduCopter's 6DoF scripting frame only;",
        "-- on ArduSub put the same factors in SUB_FRAME_CUSTOM of AP_Motors6DOF::setup_motors.",
    ]
    for i, row in enumerate(factors.tolist()):
        numbers = ", ".join(f"{v:.9g}" for v in row)
        lines.append(f"Motors_6DoF:add_motor({i}, {numbers}, true, {i + 1})")
    lines.append(f"assert(Motors_6DoF:init({m}), 'unable to set up {m} motors')")
    return "\n".join(lines) + "\n"


def write(files: dict[str, str], out: Path) -> list[Path]:
    """Write ``files`` (name -> text) into directory ``out``; the paths written."""
    paths = []
    for file_name, text in files.items():
        path = out / file_name
        path.write_text(text)
        paths.append(path)
    return paths
