"""The fuzz profile: every allocator on every path against an independent HiGHS oracle, counting failures.

    python -m benchmarks.fuzz --cases 100000 [--out fuzz.csv] [--seed 0]

Problems: real layouts (Odin, planar-six and vectored-eight of :mod:`plant.layouts`, the BlueROV2 Heavy
of :mod:`plant.vehicles`, and ArduSub's built-in frames, :data:`plant.frames.ARDUSUB_FRAMES`) x bound
sets (the paper's [-1, 1], a T200's reverse 0.8, random asymmetric) x weights (healthy, random partial
faults, one and two dead thrusters; and per-row weights in batches) x demands (zero, attainable,
unattainable, huge 1e20 to 1e308) x per-call boxes (a rate box around a random previous thrust, which
may exclude zero).

Paths: ``allocate``, ``allocate(box)``, ``allocate_many`` with shared and with per-row weights,
``plan.thrust``, ``plan.solve``, ``plan.solve(box)`` and ``plan.solve_many``. Counted per allocator
and path (:data:`COUNTS`):

* ``wrong``: an exact method (:data:`EXACT`) missing an attainable demand (residual above
  :data:`TOLERANCE`); a minimum-utilisation method (:data:`MIN_UTILISATION`) also using more than the
  oracle's t* (static bounds), or, beyond the attainable set, not giving tau / t*;
* ``out_of_bounds``: a thrust outside its bounds or box by more than :data:`BOUND_TOLERANCE`;
* ``non_finite``: NaN or infinity in a thrust;
* ``raised``: an exception past the safety net;
* ``rescued``: answers the safety net gave in the method's place (the method's failures it caught);
* ``history``: a probe asked first and again after every other call that changed by more than
  :data:`HISTORY_TOLERANCE`.

The oracle is scipy's HiGHS (``scipy.optimize.linprog``), sharing no code with the package: the minimum
utilisation t* = min t s.t. B W T = tau, lower t <= T <= upper t over the live thrusters (dead ones fixed
at their box's point nearest zero), in the box if there is one; huge demands use homogeneity,
t*(tau) = |tau| t*(tau / |tau|).
"""

from __future__ import annotations

import argparse
import math
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import linprog
from tqdm import tqdm

import allocators
from plant.frames import ARDUSUB_FRAMES, from_ardusub
from plant.layouts import LAYOUTS

#: The exact methods: each must meet every attainable demand.
EXACT: frozenset[str] = frozenset({"linf", "linf-cvxpy", "casadi", "direct", "qp", "qp-osqp"})
#: The minimum-utilisation methods (Eq. 21): each must also reach the oracle's t* and, beyond the
#: attainable set (static bounds), give tau / t*.
MIN_UTILISATION: frozenset[str] = frozenset({"linf", "linf-cvxpy", "casadi"})
#: A demand is met when max_j |tau_j - achieved_j| <= TOLERANCE max(1, ||tau||_inf).
TOLERANCE = 1e-6
#: How far outside a bound a thrust may lie (round-off) before it counts as out of bounds.
BOUND_TOLERANCE = 1e-9
#: How much a repeated probe may change before it counts as history-dependent.
HISTORY_TOLERANCE = 1e-9
#: Demands with t* within this of 1 are neither attainable nor unattainable for the checks (the oracle's
#: own accuracy is ~1e-9; a margin keeps a verdict from resting on it).
MARGIN = 1e-6
#: The counts of the table, per allocator and path.
COUNTS: tuple[str, ...] = ("cases", "wrong", "out_of_bounds", "non_finite", "raised", "rescued", "history")
PATHS: tuple[str, ...] = (
    "allocate",
    "allocate(box)",
    "allocate_many(shared)",
    "allocate_many(per-row)",
    "plan.thrust",
    "plan.solve",
    "plan.solve(box)",
    "plan.solve_many",
)


def layouts() -> dict[str, np.ndarray]:
    """Every layout of the profile, normalised so that each row's absolute sum is 1 (Eq. 12's rule)."""
    from plant.vehicles.bluerov2_heavy import bluerov2_heavy

    found = {name: build() for name, build in LAYOUTS.items()}
    found["bluerov2-heavy"] = bluerov2_heavy().effectiveness
    found.update((f"ardusub-{name}", from_ardusub(name).effectiveness) for name in ARDUSUB_FRAMES)
    return {name: b / np.abs(b).sum(axis=1, keepdims=True) for name, b in found.items()}


# -- the oracle ------------------------------------------------------------------------------------------


def oracle_utilisation(
    effective: np.ndarray,
    demand: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    live: np.ndarray,
    box: tuple[np.ndarray, np.ndarray] | None = None,
) -> float:
    """t* by HiGHS (module docstring); ``inf`` if no thrust (in the box) meets the demand."""
    size = float(np.max(np.abs(demand), initial=0.0))
    if size == 0.0 and box is None:
        return 0.0
    scale = size if box is None else 1.0
    tau = demand / scale
    k, m = effective.shape
    low, high = (lower, upper) if box is None else box
    fixed = np.clip(0.0, low, high)
    rows, rhs = [], []
    for i in np.flatnonzero(live):
        for sign, bound in ((1.0, upper[i]), (-1.0, lower[i])):
            row = np.zeros(m + 1)
            row[i], row[m] = sign, -sign * bound
            rows.append(row)
            rhs.append(0.0)
    variable_bounds = [
        (float(low[i]), float(high[i])) if box is not None and live[i] else (None, None) for i in range(m)
    ]
    for i in np.flatnonzero(~live):
        variable_bounds[i] = (float(fixed[i]), float(fixed[i]))
    result = linprog(
        c=np.r_[np.zeros(m), 1.0],
        A_ub=np.array(rows) if rows else None,
        b_ub=np.array(rhs) if rhs else None,
        A_eq=np.hstack([effective, np.zeros((k, 1))]),
        b_eq=tau,
        bounds=[*variable_bounds, (0.0, None)],
        method="highs",
        options={"primal_feasibility_tolerance": 1e-10, "dual_feasibility_tolerance": 1e-10},
    )
    if result.status == 2:
        return math.inf
    if result.status != 0:
        return math.nan  # the oracle could not decide: no verdict on this case
    return float(result.fun) * scale


# -- the problems -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Group:
    """One (layout, bounds, weights) with its demands, boxes and their oracle verdicts."""

    layout: str
    effectiveness: np.ndarray
    bounds: str
    lower: np.ndarray
    upper: np.ndarray
    weights: np.ndarray
    per_row: np.ndarray  # (N, m) weights for the per-row batch
    demands: np.ndarray  # (N, k)
    boxes: tuple[np.ndarray, np.ndarray]  # (N, m) each
    optimum: np.ndarray  # (N,) t* in the static bounds
    box_optimum: np.ndarray  # (N,) t* in the boxes
    row_optimum: np.ndarray  # (N,) t* under the per-row weights


def _live(effectiveness: np.ndarray, weights: np.ndarray) -> np.ndarray:
    columns = np.linalg.norm(effectiveness * weights, axis=0)
    return (weights > 0.0) & (columns > 1e-6 * columns.max(initial=0.0))


def _bound_sets(m: int, rng: np.random.Generator) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {
        "symmetric": (-np.ones(m), np.ones(m)),
        "t200": (np.full(m, -0.8), np.ones(m)),
        "random": (-rng.uniform(0.5, 1.5, m), rng.uniform(0.5, 1.5, m)),
    }


def _weight_sets(m: int, rng: np.random.Generator) -> list[np.ndarray]:
    partial = np.where(rng.random(m) < 0.5, rng.uniform(0.2, 1.0, m), 1.0)
    one_dead, two_dead = np.ones(m), np.ones(m)
    one_dead[rng.integers(m)] = 0.0
    two_dead[rng.choice(m, size=2, replace=False)] = 0.0
    return [np.ones(m), partial, one_dead, two_dead]


def _demands(
    effectiveness: np.ndarray,
    weights: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    count: int,
    rng: np.random.Generator,
) -> np.ndarray:
    """Zero, attainable (inside the zonotope B W [lower, upper]), unattainable and huge demands."""
    k, m = effectiveness.shape
    effective = effectiveness * weights
    inside = (rng.uniform(size=(count, m)) * (upper - lower) + lower) @ effective.T * rng.uniform(0.1, 0.95)
    beyond = rng.normal(size=(count, k)) * rng.choice([0.5, 2.0, 10.0], size=(count, 1))
    huge = rng.normal(size=(count, k)) * 10.0 ** rng.uniform(20, 307.5, size=(count, 1))
    kind = rng.choice(4, size=count, p=[0.05, 0.5, 0.3, 0.15])
    demands = np.where((kind == 1)[:, None], inside, np.where((kind == 2)[:, None], beyond, huge))
    demands[kind == 0] = 0.0
    return np.clip(demands, -1.7e308, 1.7e308)


def _boxes(
    lower: np.ndarray, upper: np.ndarray, count: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """Rate boxes [T_prev - r, T_prev + r] within the bounds, T_prev random; some exclude zero."""
    m = lower.size
    previous = rng.uniform(size=(count, m)) * (upper - lower) + lower
    rate = rng.uniform(0.05, 0.6, size=(count, 1))
    return np.maximum(lower, previous - rate), np.minimum(upper, previous + rate)


def groups(cases: int, seed: int = 0) -> Iterator[Group]:
    """Every (layout, bounds, weights) once, with enough demands each that every allocator on every path
    sees at least ``cases`` allocation cases in all (at least 4 demands per group)."""
    rng = np.random.default_rng(seed)
    shapes = layouts()
    combinations = sum(len(_bound_sets(1, rng)) * len(_weight_sets(2, rng)) for _ in shapes)
    applicable = len(allocators.names()) - 1  # qpso-1d refuses layouts without a 1-D null space
    demands = max(4, math.ceil(cases / (combinations * len(PATHS) * applicable)))
    for layout, b in shapes.items():
        m = b.shape[1]
        for bounds, (lower, upper) in _bound_sets(m, rng).items():
            weight_sets = _weight_sets(m, rng)
            for weights in weight_sets:
                taus = _demands(b, weights, lower, upper, demands, rng)
                per_row = np.array([weight_sets[i % len(weight_sets)] for i in range(demands)])
                boxes = _boxes(lower, upper, demands, rng)
                live = _live(b, weights)
                optimum = np.array([oracle_utilisation(b * weights, t, lower, upper, live) for t in taus])
                box_optimum = np.array(
                    [
                        oracle_utilisation(b * weights, t, lower, upper, live, (lo, hi))
                        for t, lo, hi in zip(taus, *boxes, strict=True)
                    ]
                )
                row_optimum = np.array(
                    [
                        oracle_utilisation(b * w, t, lower, upper, _live(b, w))
                        for t, w in zip(taus, per_row, strict=True)
                    ]
                )
                yield Group(
                    layout,
                    b,
                    bounds,
                    lower,
                    upper,
                    weights,
                    per_row,
                    taus,
                    boxes,
                    optimum,
                    box_optimum,
                    row_optimum,
                )


# -- the checks -------------------------------------------------------------------------------------------


def verdicts(
    name: str,
    effectiveness: np.ndarray,
    weights: np.ndarray,
    demand: np.ndarray,
    thrust: np.ndarray,
    low: np.ndarray,
    high: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    optimum: float,
    boxed: bool,
) -> Counter[str]:
    """The failure counts of one answer (module docstring)."""
    found: Counter[str] = Counter()
    if not np.all(np.isfinite(thrust)):
        found["non_finite"] += 1
        return found
    if np.any(thrust < low - BOUND_TOLERANCE) or np.any(thrust > high + BOUND_TOLERANCE):
        found["out_of_bounds"] += 1
    if name not in EXACT or math.isnan(optimum):
        return found
    achieved = effectiveness @ (weights * thrust)
    scale = max(1.0, float(np.max(np.abs(demand), initial=0.0)))
    live = _live(effectiveness, weights)
    utilisation = float(np.max(np.maximum(thrust / upper, thrust / lower)[live], initial=0.0))
    if optimum <= 1.0 - MARGIN:
        met = np.max(np.abs(achieved - demand), initial=0.0) <= TOLERANCE * scale
        optimal = boxed or name not in MIN_UTILISATION or utilisation <= optimum + TOLERANCE
        if not (met and optimal):
            found["wrong"] += 1
    elif not boxed and name in MIN_UTILISATION and 1.0 + MARGIN <= optimum < math.inf:
        target = demand / optimum  # the direction-preserving maximum T* / t*
        if np.max(np.abs(achieved - target), initial=0.0) > TOLERANCE * max(1.0, np.abs(target).max()):
            found["wrong"] += 1
    return found


def _count(
    cell: Counter[str],
    name: str,
    group: Group,
    answers: Answers,
    weights: np.ndarray,
    optimum: np.ndarray,
    boxed: bool,
) -> None:
    """Add one path's answers on ``group`` to its ``cell`` of the table."""
    cell["cases"] += len(answers.thrust)
    cell["raised"] += int(answers.raised.sum())
    cell["rescued"] += int(answers.rescued.sum())
    for i in np.flatnonzero(~answers.raised):
        low, high = (group.boxes[0][i], group.boxes[1][i]) if boxed else (group.lower, group.upper)
        found = verdicts(
            name,
            group.effectiveness,
            weights[i],
            group.demands[i],
            answers.thrust[i],
            low,
            high,
            group.lower,
            group.upper,
            float(optimum[i]),
            boxed,
        )
        cell.update(found)


@dataclass(frozen=True)
class Answers:
    """One path's answers for a group's N demands: thrust (N, m), and per row raised / rescued."""

    thrust: np.ndarray
    raised: np.ndarray
    rescued: np.ndarray

    @classmethod
    def one_by_one(cls, call: Callable[[int], np.ndarray | allocators.Allocation], n: int, m: int) -> Answers:
        """``call(i)`` for each row: an Allocation, or a bare thrust (``plan.thrust``)."""
        thrust, raised, rescued = np.full((n, m), np.nan), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        for i in range(n):
            try:
                answer = call(i)
            except Exception:  # past the safety net
                raised[i] = True
                continue
            if isinstance(answer, allocators.Allocation):
                thrust[i], rescued[i] = answer.thrust, answer.rescued
            else:
                thrust[i] = answer
        return cls(thrust, raised, rescued)

    @classmethod
    def batch(cls, call: Callable[[], allocators.AllocationBatch], n: int, m: int) -> Answers:
        """One batch call; if it raises, every row raised."""
        try:
            found = call()
        except Exception:
            return cls(np.full((n, m), np.nan), np.ones(n, dtype=bool), np.zeros(n, dtype=bool))
        return cls(np.asarray(found.thrust, dtype=float), np.zeros(n, dtype=bool), found.rescued)


def fuzz_group(name: str, group: Group, table: dict[tuple[str, str], Counter[str]]) -> None:
    """Every path of allocator ``name`` on ``group``, counted into ``table``."""
    try:
        allocator = allocators.create(name, group.effectiveness, bounds=(group.lower, group.upper))
    except allocators.EffectivenessError:  # the one documented refusal (qpso-1d needs a 1-D null space)
        return
    taus, w, m = group.demands, group.weights, group.effectiveness.shape[1]
    n = len(taus)
    lo, hi = group.boxes
    shared = np.broadcast_to(w, (n, m))
    probe = Answers.one_by_one(lambda i: allocator.allocate(taus[i], w), 1, m)
    plan = allocator.prepare(w)
    paths: list[tuple[str, Answers, np.ndarray, np.ndarray, bool]] = [
        (
            "allocate",
            Answers.one_by_one(lambda i: allocator.allocate(taus[i], w), n, m),
            shared,
            group.optimum,
            False,
        ),
        (
            "allocate(box)",
            Answers.one_by_one(lambda i: allocator.allocate(taus[i], w, lower=lo[i], upper=hi[i]), n, m),
            shared,
            group.box_optimum,
            True,
        ),
        (
            "allocate_many(shared)",
            Answers.batch(lambda: allocator.allocate_many(taus, w), n, m),
            shared,
            group.optimum,
            False,
        ),
        (
            "allocate_many(per-row)",
            Answers.batch(lambda: allocator.allocate_many(taus, group.per_row), n, m),
            group.per_row,
            group.row_optimum,
            False,
        ),
        (
            "plan.thrust",
            Answers.one_by_one(lambda i: plan.thrust(taus[i]), n, m),
            shared,
            group.optimum,
            False,
        ),
        ("plan.solve", Answers.one_by_one(lambda i: plan.solve(taus[i]), n, m), shared, group.optimum, False),
        (
            "plan.solve(box)",
            Answers.one_by_one(lambda i: plan.solve(taus[i], lower=lo[i], upper=hi[i]), n, m),
            shared,
            group.box_optimum,
            True,
        ),
        ("plan.solve_many", Answers.batch(lambda: plan.solve_many(taus), n, m), shared, group.optimum, False),
    ]
    for path, answers, weights, optimum, boxed in paths:
        _count(table[(name, path)], name, group, answers, weights, optimum, boxed)
    again = Answers.one_by_one(lambda i: allocator.allocate(taus[i], w), 1, m)
    first, last = probe.thrust[0], again.thrust[0]
    if (
        np.isfinite(first).all()
        and np.isfinite(last).all()
        and np.max(np.abs(last - first)) > HISTORY_TOLERANCE
    ):
        table[(name, "allocate")]["history"] += 1


def run(cases: int = 100_000, seed: int = 0, progress: bool = True) -> pd.DataFrame:
    """The count table: one row per (allocator, path), the columns of :data:`COUNTS`."""
    names = allocators.names()
    table: dict[tuple[str, str], Counter[str]] = {(n, p): Counter() for n in names for p in PATHS}
    every = list(groups(cases, seed))
    with tqdm(total=len(every) * len(names), unit="group", disable=not progress, desc="fuzz") as bar:
        for group in every:
            for name in names:
                fuzz_group(name, group, table)
                bar.update()
    rows = [{"allocator": n, "path": p, **{c: table[(n, p)][c] for c in COUNTS}} for n, p in table]
    return pd.DataFrame(rows, columns=["allocator", "path", *COUNTS])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.fuzz", description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=100_000, help="allocation cases at least (default 1e5)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the problems (default 0)")
    parser.add_argument("--out", metavar="CSV", help="also write the count table here")
    args = parser.parse_args(argv)
    found = run(args.cases, args.seed)
    from benchmarks import atomic
    from benchmarks.markdown import markdown_table

    print(markdown_table(found))
    totals = found[list(COUNTS)].sum()
    print(" ".join(f"{name}={int(value)}" for name, value in totals.items()))
    if args.out:
        atomic.write_csv(found, args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
