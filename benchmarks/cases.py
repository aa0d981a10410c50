"""Benchmark test sets as data: layouts x fault patterns x demands, seeded, each case with a stable id.

A case is one allocation problem: a layout's effectiveness B, weights W (Eq. 14) and a demand tau. Per
layout the fault patterns are: healthy, each thruster dead (w_i = 0), the paper's partial faults
W = diag(1/2 1 1 1) and diag(1 3/4 1/2 1) of Tables 1-2 (for layouts with 4 thrusters and 3 DOFs) and
random partial faults. Per (layout, fault) the demands are: a grid, uniform random demands, random
directions scaled onto the boundary of the attainable set (||T*||_inf = 1, T* the minimum-l-infinity
thrust of Eq. 21) and the same directions ``beyond`` times further out, and, under the paper's faults,
the paper's own demand.

Every random draw comes from a generator seeded by (seed, the label of what is drawn), so a case does not
depend on which other cases are built, and the same seed gives the same ids and numbers everywhere.
Ids read ``layout/fault/demand``, e.g. ``odin/dead-1/boundary-003``.
"""

from __future__ import annotations

import fnmatch
import itertools
import zlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
from tqdm import tqdm

from allocators import ODIN_EFFECTIVENESS
from allocators.base import Shaped
from allocators.exact import Attainable, attainable
from allocators.rank import Decomposition
from allocators.validation import check_bounds, check_effectiveness
from benchmarks.paper import PUBLISHED

#: linf optima up to 1 + ATTAINABLE_SLACK count as attainable (boundary demands sit at 1 +- round-off).
ATTAINABLE_SLACK = 1e-9


@dataclass(frozen=True, eq=False)
class Layout(Shaped):
    """A named effectiveness matrix B (k DOFs x m thrusters, normalised as Eq. 12) and its thrust bounds.

    ``bounds`` (lower, upper), each a scalar or one value per thruster with lower < 0 < upper; ``None``
    is the allocators' default (-1, 1). The cases' t* and every allocator of the benchmark use them.
    """

    name: str
    effectiveness: np.ndarray = field(repr=False)
    bounds: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "effectiveness", check_effectiveness(self.effectiveness))
        if self.bounds is not None:
            lower, upper = check_bounds(self.bounds, self.thrusters)
            object.__setattr__(self, "bounds", (tuple(lower.tolist()), tuple(upper.tolist())))


ODIN = Layout("odin", ODIN_EFFECTIVENESS)


@dataclass(frozen=True)
class Case:
    """One allocation problem and its reference: t* = min ||T||_inf s.t. B W T = tau (Eq. 21)."""

    id: str
    layout: str
    fault: str
    kind: str
    demand: tuple[float, ...]
    weights: tuple[float, ...]
    linf_optimum: float

    @property
    def attainable(self) -> bool:
        """Some thrust within the layout's bounds (default |T_i| <= 1) delivers the demand exactly."""
        return self.linf_optimum <= 1.0 + ATTAINABLE_SLACK


@dataclass(frozen=True)
class CaseSet:
    """Layouts and the cases built on them, in a fixed order."""

    layouts: tuple[Layout, ...]
    cases: tuple[Case, ...]

    def __len__(self) -> int:
        return len(self.cases)

    @property
    def ids(self) -> tuple[str, ...]:
        return tuple(case.id for case in self.cases)

    def layout(self, name: str) -> Layout:
        return next(layout for layout in self.layouts if layout.name == name)

    def select(self, patterns: Sequence[str]) -> CaseSet:
        """The cases whose id matches any of the shell-style ``patterns`` (e.g. ``odin/table-*/*``)."""
        chosen = tuple(c for c in self.cases if any(fnmatch.fnmatchcase(c.id, p) for p in patterns))
        return CaseSet(self.layouts, chosen)

    def groups(self) -> dict[tuple[str, str], tuple[Case, ...]]:
        """Cases by (layout, fault), in order: the unit a benchmark worker solves with one allocator."""
        grouped: dict[tuple[str, str], list[Case]] = {}
        for case in self.cases:
            grouped.setdefault((case.layout, case.fault), []).append(case)
        return {key: tuple(cases) for key, cases in grouped.items()}


def _rng(seed: int, label: str) -> np.random.Generator:
    return np.random.default_rng([seed, zlib.crc32(label.encode())])


def fault_patterns(layout: Layout, seed: int, random_faults: int) -> dict[str, tuple[float, ...]]:
    """name -> weights: healthy, ``dead-i``, the paper's ``table-1`` / ``table-2``, ``partial-ii``.

    A random partial fault draws every weight uniformly from [0.25, 1].
    """
    m = layout.thrusters
    faults = {"healthy": (1.0,) * m}
    for i in range(m):
        faults[f"dead-{i + 1}"] = tuple(0.0 if j == i else 1.0 for j in range(m))
    for number, table in enumerate(PUBLISHED, start=1):
        if len(table.weights) == m and len(table.demand) == layout.dofs:
            faults[f"table-{number}"] = table.weights
    draws = _rng(seed, f"{layout.name}/faults").uniform(0.25, 1.0, size=(random_faults, m))
    for i, weights in enumerate(draws):
        faults[f"partial-{i + 1:02d}"] = tuple(float(w) for w in weights)
    return faults


def grid_demands(dofs: int, span: float, points: int) -> np.ndarray:
    """Every combination of ``points`` levels in [-span, span] per DOF, the origin left out."""
    levels = np.linspace(-span, span, points)
    grid = np.array(list(itertools.product(levels, repeat=dofs)))
    return grid[np.any(grid != 0.0, axis=1)]


def boundary_demands(
    layout: Layout,
    weights: np.ndarray,
    rng: np.random.Generator,
    count: int,
    reachable: Attainable | None = None,
) -> np.ndarray:
    """``count`` random directions in the range of B W, each scaled so that t* = 1 (Eq. 21);
    ``reachable``: the attainable set of (B, W, the layout's bounds) if already built."""
    basis = Decomposition(layout.effectiveness * weights).range_basis
    if basis.shape[1] == 0:
        return np.empty((0, layout.dofs))
    directions = rng.standard_normal((count, basis.shape[1])) @ basis.T
    if reachable is None:
        reachable = attainable(layout.effectiveness, weights, layout.bounds)
    return directions / np.asarray(reachable.gauge(directions))[:, None]


def build_cases(
    layouts: Iterable[Layout] = (ODIN,),
    *,
    seed: int = 0,
    random_faults: int = 4,
    grid_span: float = 0.4,
    grid_points: int = 3,
    random_demands: int = 20,
    random_span: float = 0.5,
    boundary: int = 10,
    beyond: float = 1.2,
    patterns: Sequence[str] | None = None,
    progress: bool = False,
) -> CaseSet:
    """The benchmark set: for each layout, fault pattern and demand family, one :class:`Case`.

    The attainable set of each (layout, fault) is built once and gauges all of its demands at once (on a
    6 x 8 layout building it is the costly part, about 0.1-1.5 s). ``patterns`` (shell-style, as
    :meth:`CaseSet.select`) keeps only the cases whose id matches one and builds no set for a fault
    without such a case; the cases kept are those ``select`` would keep. ``progress`` shows a bar on
    stderr, one tick per (layout, fault) built.

    Raises
    ------
    ValueError
        For layout names that are not unique, or ``patterns`` that match no case id (before any set is
        built).
    """
    layouts = tuple(layouts)
    names = [layout.name for layout in layouts]
    if len(set(names)) != len(names):
        raise ValueError(f"layout names must be unique, got {names}")
    plan = []
    for layout in layouts:
        grid = grid_demands(layout.dofs, grid_span, grid_points)
        for fault, weight_tuple in fault_patterns(layout, seed, random_faults).items():
            label = f"{layout.name}/{fault}"
            ranked = Decomposition(layout.effectiveness * np.array(weight_tuple)).range_basis.shape[1] > 0
            counts = {"grid": len(grid), "random": random_demands, "boundary": boundary * ranked,
                      "beyond": boundary * ranked}  # fmt: skip
            ids = [f"{kind}-{i:03d}" for kind, count in counts.items() for i in range(count)]
            ids += ["paper"] * _is_paper(layout, weight_tuple)
            kept = {
                i
                for i in ids
                if patterns is None or any(fnmatch.fnmatchcase(f"{label}/{i}", p) for p in patterns)
            }
            if kept:
                plan.append((layout, fault, weight_tuple, grid, kept))
    if patterns is not None and not plan:
        raise ValueError(f"no case id matches {' '.join(patterns)}")
    cases: list[Case] = []
    with tqdm(total=len(plan), desc="building cases", unit="fault", disable=not progress, leave=False) as bar:
        for layout, fault, weight_tuple, grid, kept in plan:
            families = (grid, random_demands, random_span, boundary, beyond)
            cases += _fault_cases(layout, fault, weight_tuple, families, seed, kept)
            bar.update()
    return CaseSet(layouts, tuple(cases))


def _is_paper(layout: Layout, weight_tuple: tuple[float, ...]) -> bool:
    return any(t.weights == weight_tuple and len(t.demand) == layout.dofs for t in PUBLISHED)


def _fault_cases(
    layout: Layout,
    fault: str,
    weight_tuple: tuple[float, ...],
    families: tuple[np.ndarray, int, float, int, float],
    seed: int,
    kept: set[str],
) -> list[Case]:
    """The cases of one (layout, fault) named in ``kept``, gauged by one attainable set.

    ``families``: the grid, the random demands' count and span, the boundary count, the beyond factor.
    """
    grid, random_demands, random_span, boundary, beyond = families
    weights = np.array(weight_tuple)
    label = f"{layout.name}/{fault}"
    reachable = attainable(layout.effectiveness, weights, layout.bounds)
    on_boundary = boundary_demands(layout, weights, _rng(seed, f"{label}/boundary"), boundary, reachable)
    demands = {
        "grid": grid,
        "random": _rng(seed, f"{label}/random").uniform(
            -random_span, random_span, (random_demands, layout.dofs)
        ),
        "boundary": on_boundary,
        "beyond": beyond * on_boundary,
    }
    named = [
        (f"{kind}-{i:03d}", kind, demand) for kind, rows in demands.items() for i, demand in enumerate(rows)
    ]
    named += [
        ("paper", "paper", np.array(table.demand))
        for table in PUBLISHED
        if table.weights == weight_tuple and len(table.demand) == layout.dofs
    ]
    named = [entry for entry in named if entry[0] in kept]
    optima = np.asarray(reachable.gauge(np.array([demand for _, _, demand in named])), dtype=float)
    return [
        Case(
            id=f"{label}/{name}",
            layout=layout.name,
            fault=fault,
            kind=kind,
            demand=tuple(float(x) for x in demand),
            weights=tuple(float(w) for w in weights),
            linf_optimum=float(optimum),
        )
        for (name, kind, demand), optimum in zip(named, optima, strict=True)
    ]
