"""Speed and accuracy of allocators measured in one run, as ratios to ``linf``.

Absolute times drift by up to ~1.6x on shared machines (docs/solver-facts.md), so the figures that mean
something are the ratios of one run. ``allocator_speed`` times the public ``allocate`` per call (input
checks and bookkeeping included: what a controller pays); ``batch_speed`` times ``allocate_many``;
``core_speed`` measures the allocation core's targets on Odin, ``plant.layouts.vectored_eight`` and the
BlueROV2 Heavy: ``plan.thrust`` per call (median, p99.9 and max over 1e5 demands: the explicit map has a
fixed operation count), public ``allocate`` against ``linf-cvxpy`` on the same layout, ``allocate_many``
throughput up to N = 1e6 and its peak extra memory (tracemalloc, which numpy reports to).

    python -m benchmarks.speed            # prints every table; the README's speed table comes from it
    python -m benchmarks.speed --targets  # issue 15's tables only (the per-method tables take minutes)
"""

from __future__ import annotations

import os
import time
import tracemalloc
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from typing import Any

import numpy as np
import pandas as pd

import allocators
from allocators import kernel
from plant.layouts import attainable_demands

#: Labels for option variants of registered allocators: label -> (registry name, options).
VARIANTS: dict[str, tuple[str, dict[str, Any]]] = {
    "casadi-qp": ("casadi", {"problem": "qp"}),
    "qp-osqp-warm": ("qp-osqp", {"warm_start": True}),
}


def build(label: str, effectiveness: np.ndarray | None = None) -> allocators.Allocator:
    """A registered allocator by name, or one of :data:`VARIANTS` by label."""
    name, options = VARIANTS.get(label, (label, {}))
    return allocators.create(name, effectiveness, **options)


def _rows(weights: np.ndarray | None, demands: np.ndarray, thrusters: int) -> np.ndarray:
    w = np.ones(thrusters) if weights is None else np.asarray(weights, dtype=float)
    return np.broadcast_to(w, (demands.shape[0], thrusters))


def allocator_speed(
    names: Sequence[str],
    demands: np.ndarray,
    weights: np.ndarray | None = None,
    repeat: int = 3,
    *,
    effectiveness: np.ndarray | None = None,
) -> pd.DataFrame:
    """Per-call time and accuracy of each allocator over the same demands (N, k), one row per name.

    ``weights`` is None (healthy), one (m,) vector or (N, m). Every demand is allocated ``repeat`` times
    per allocator. Columns: ``median_us`` and ``p95_us``, the wall time of one ``allocate`` call;
    ``solve_us``, the median of its ``solve_time`` (the method and the bound guard, without the input
    checks and the bookkeeping); ``ratio_to_linf``, median_us / linf's (``linf`` is always measured);
    ``max_error`` = max |achieved - demand|; ``linf_gap`` = max (||T||_inf - ||T_linf||_inf) over the
    demands linf finds attainable (~0 for an exact min-l-inf method).
    """
    labels = list(dict.fromkeys(["linf", *names]))
    taus = np.asarray(demands, dtype=float)
    reference = build("linf", effectiveness)
    w = _rows(weights, taus, reference.thrusters)
    exact = reference.allocate_many(taus, w)
    exact_norm = np.max(np.abs(exact.thrust), axis=1)
    records = []
    for label in labels:
        allocator = build(label, effectiveness)
        wall = np.empty((repeat, len(taus)))
        solve = np.empty((repeat, len(taus)))
        errors, gaps = np.empty(len(taus)), np.empty(len(taus))
        for r in range(repeat):
            for i, (tau, wi) in enumerate(zip(taus, w, strict=True)):
                start = time.perf_counter()
                result = allocator.allocate(tau, wi)
                wall[r, i] = time.perf_counter() - start
                solve[r, i] = result.solve_time
                errors[i] = np.max(np.abs(result.achieved - tau))  # the same on every repeat
                gaps[i] = np.max(np.abs(result.thrust)) - exact_norm[i]
        records.append(
            {
                "method": label,
                "median_us": 1e6 * np.median(wall),
                "p95_us": 1e6 * np.percentile(wall, 95),
                "solve_us": 1e6 * np.median(solve),
                "max_error": np.max(errors),
                "linf_gap": np.max(gaps[exact.feasible], initial=0.0),
            }
        )
    frame = pd.DataFrame(records).set_index("method")
    frame.insert(3, "ratio_to_linf", frame["median_us"] / frame["median_us"].loc["linf"])
    return frame


def batch_speed(
    names: Sequence[str],
    demands: np.ndarray,
    weights: np.ndarray | None = None,
    repeat: int = 5,
    *,
    effectiveness: np.ndarray | None = None,
) -> pd.DataFrame:
    """``allocate_many`` throughput: allocations per second, median and best of ``repeat`` batches (after
    a 10-row warm-up that builds the plan)."""
    taus = np.asarray(demands, dtype=float)
    records = []
    for label in names:
        allocator = build(label, effectiveness)
        allocator.allocate_many(taus[:10], None if weights is None or np.ndim(weights) == 1 else weights[:10])
        elapsed = []
        for _ in range(repeat):
            start = time.perf_counter()
            allocator.allocate_many(taus, weights)
            elapsed.append(time.perf_counter() - start)
        records.append(
            {
                "method": label,
                "rows": len(taus),
                "median_per_s": len(taus) / np.median(elapsed),
                "best_per_s": len(taus) / np.min(elapsed),
            }
        )
    return pd.DataFrame(records).set_index("method")


def odin_demands(count: int, weights: np.ndarray, seed: int = 0) -> np.ndarray:
    """``count`` attainable demands for Odin under one weight vector (half of them larger, see layouts)."""
    rng = np.random.default_rng(seed)
    return attainable_demands(allocators.ODIN_EFFECTIVENESS, np.broadcast_to(weights, (count, 4)), rng)


def core_layouts() -> dict[str, tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]]:
    """name -> (effectiveness, static bounds) of the layouts the core's targets are stated on.

    Odin (12 facets), ``plant.layouts.vectored_eight`` and the BlueROV2 Heavy with its T200 bounds (24
    degenerate facets each: their thrusters are parallel in pairs), and a 6 x 8 layout in general position
    (2 C(8, 5) = 112 facets, none degenerate).
    """
    from plant import vehicles
    from plant.layouts import vectored_eight

    heavy = vehicles.get("bluerov2-heavy")
    generic = np.random.default_rng(42).normal(size=(6, 8))
    return {
        "odin": (allocators.ODIN_EFFECTIVENESS, None),
        "vectored-eight": (vectored_eight(), None),
        "bluerov2-heavy": (heavy.effectiveness, heavy.bounds),
        "generic-6x8": (generic / np.abs(generic).sum(axis=1, keepdims=True), None),
    }


def _best_of(repeat: int, call: Callable[[], object]) -> tuple[float, float]:
    """The shortest wall time and the shortest process CPU time [s] of ``repeat`` calls.

    The CPU time (all threads of this process) is what the call cost this process whatever share of the
    machine it got: on a machine shared with other jobs the wall time also counts their turns (this one
    had 2 cores and up to 16 runnable processes), so both are reported, the wall time being the target's.
    """
    wall, cpu = np.inf, np.inf
    for _ in range(repeat):
        start, start_cpu = time.perf_counter(), time.process_time()
        call()
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return wall, cpu


def _per_call(call: object, demands: np.ndarray) -> np.ndarray:
    """Wall time [s] of ``call(demand)`` for each row."""
    times = np.empty(len(demands))
    clock = time.perf_counter
    for i, demand in enumerate(demands):
        start = clock()
        call(demand)  # type: ignore[operator]
        times[i] = clock() - start
    return times


def core_speed(
    calls: int = 100_000,
    checked: int = 2_000,
    cvxpy_calls: int = 300,
    rows: Sequence[int] = (10**4, 10**5, 10**6),
) -> pd.DataFrame:
    """The allocation core's speed targets, one row per layout, measured in one run.

    Columns: ``thrust_median_us``, ``thrust_p999_us``, ``thrust_max_us`` (``linf``'s ``plan.thrust``
    over ``calls`` random demands in [-0.6, 0.6]^k, healthy weights); ``allocate_us`` (median of the
    checked public ``allocate``), ``cvxpy_us`` (``linf-cvxpy``'s) and their ratio ``allocate_speedup``;
    ``per_s_N`` (``allocate_many`` rows per second with one weight vector, best of 3 at N rows),
    ``cpu_per_s_N`` (the same per CPU second of this process, :func:`_best_of`) and ``peak_MB``
    (tracemalloc's peak of the largest batch, the inputs excluded).
    """
    records = []
    rng = np.random.default_rng(0)
    for name, (effectiveness, bounds) in core_layouts().items():
        k = effectiveness.shape[0]
        linf = allocators.create("linf", effectiveness, bounds=bounds)
        plan = linf.prepare()
        demands = rng.uniform(-0.6, 0.6, size=(calls, k))
        plan.thrust(demands[0])
        thrust = _per_call(plan.thrust, demands)
        allocate = _per_call(linf.allocate, demands[:checked])
        cvxpy = allocators.create("linf-cvxpy", effectiveness, bounds=bounds)
        cvxpy.allocate(demands[0])
        reference = _per_call(cvxpy.allocate, demands[:cvxpy_calls])
        tables = kernel.structure(effectiveness, linf.lower, linf.upper)
        record: dict[str, float | str] = {
            "layout": name,
            "planes": np.nan if tables is None else tables.tables.planes,
            "levels": np.nan if tables is None else tables.tables.levels,
            "thrust_median_us": 1e6 * np.median(thrust),
            "thrust_p999_us": 1e6 * np.percentile(thrust, 99.9),
            "thrust_max_us": 1e6 * np.max(thrust),
            "allocate_us": 1e6 * np.median(allocate),
            "cvxpy_us": 1e6 * np.median(reference),
        }
        record["allocate_speedup"] = float(record["cvxpy_us"]) / float(record["allocate_us"])
        for count in rows:
            batch = rng.uniform(-0.6, 0.6, size=(count, k))
            wall, cpu = _best_of(3, partial(linf.allocate_many, batch))
            record[f"per_s_{count:.0e}"] = count / wall
            record[f"cpu_per_s_{count:.0e}"] = count / cpu
        tracemalloc.start()
        linf.allocate_many(batch)
        record["peak_MB"] = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
        records.append(record)
    return pd.DataFrame(records).set_index("layout")


def core_markdown(core: pd.DataFrame) -> str:
    """The README's table of the core's targets, from :func:`core_speed`'s frame (one run)."""
    rows: list[tuple[str, Callable[[Any], str]]] = [
        (
            "tables: planes / levels (`allocators.kernel.flat_tables`)",
            lambda r: f"{r.planes:.0f} / {r.levels:.0f}",
        ),
        (
            "`plan.thrust` median / p99.9 / max [µs]",
            lambda r: f"{r.thrust_median_us:.1f} / {r.thrust_p999_us:.0f} / {r.thrust_max_us:.0f}",
        ),
        ("public `allocate()` [µs]", lambda r: f"{r.allocate_us:.1f}"),
        ("`linf-cvxpy` `allocate()` [µs]", lambda r: f"{r.cvxpy_us:.0f}"),
        ("`allocate()` speed-up over `linf-cvxpy`", lambda r: f"{r.allocate_speedup:.0f}x"),
    ]

    def rate(column: str) -> Callable[[Any], str]:
        return lambda record: f"{record[column]:.2g}"

    rows += [
        (f"`allocate_many` at N = {column[6:]} [rows/s]", rate(column))
        for column in core.columns
        if column.startswith("per_s_")
    ]
    rows.append(("peak extra memory, largest N [MB]", lambda r: f"{r.peak_MB:.0f}"))
    lines = ["| measure | " + " | ".join(f"`{name}`" for name in core.index) + " |"]
    lines.append("| --- |" + " --- |" * len(core.index))
    for label, cell in rows:
        lines.append(f"| {label} | " + " | ".join(cell(record) for _, record in core.iterrows()) + " |")
    return "\n".join(lines)


#: ArduSub's SUB_FRAME_VECTORED_6DOF_90DEG mixing factors (ArduPilot libraries/AP_Motors/AP_Motors6DOF.cpp,
#: add_motor_raw_6dof(motor, roll, pitch, yaw, throttle, forward, lateral)), one column per motor.
VECTORED_6DOF_90DEG = np.array(
    [[1, 1, 0, 1, 0, 0], [0, 0, 1, 0, 1, 0], [1, -1, 0, 1, 0, 0], [0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, 1],
     [-1, 1, 0, 1, 0, 0], [0, 0, -1, 0, 1, 0], [-1, -1, 0, 1, 0, 0]],
    dtype=float,
).T  # fmt: skip


def _median_us(call: Callable[[np.ndarray], object], demands: np.ndarray) -> float:
    call(demands[0])
    return 1e6 * float(np.median(_per_call(call, demands)))


def weights_speed(fresh: int = 300, cvxpy_calls: int = 200, rows: int = 10**5) -> dict[str, float]:
    """Issue 15's weight-following measures on the BlueROV2 Heavy (T200 bounds), one run.

    ``prepare_us``: median ``prepare(w)`` for ``fresh`` weight vectors never seen before; ``cvxpy_us``:
    median ``linf-cvxpy`` ``allocate``; ``per_row_per_s``: ``allocate_many`` rows per second at ``rows``
    rows each with its own weights (best of 3), ``per_row_cpu_per_s`` the same per CPU second
    (:func:`_best_of`).
    """
    from plant import vehicles

    heavy = vehicles.get("bluerov2-heavy")
    b, bounds = heavy.effectiveness, heavy.bounds
    rng = np.random.default_rng(3)
    linf = allocators.create("linf", b, bounds=bounds)
    linf.prepare()
    weights = rng.uniform(0.2, 1.0, size=(fresh, b.shape[1]))
    times = np.empty(fresh)
    for i, w in enumerate(weights):
        start = time.perf_counter()
        linf.prepare(w)
        times[i] = time.perf_counter() - start
    demands = rng.uniform(-0.6, 0.6, size=(cvxpy_calls, b.shape[0]))
    cvxpy = _median_us(allocators.create("linf-cvxpy", b, bounds=bounds).allocate, demands)
    batch = rng.uniform(-0.6, 0.6, size=(rows, b.shape[0]))
    own = rng.uniform(0.2, 1.0, size=(rows, b.shape[1]))
    wall, cpu = _best_of(3, lambda: linf.allocate_many(batch, own))
    return {
        "prepare_us": 1e6 * float(np.median(times)),
        "cvxpy_us": cvxpy,
        "per_row_per_s": rows / wall,
        "per_row_cpu_per_s": rows / cpu,
    }


def large_layout_speed(calls: int = 200, cvxpy_calls: int = 100) -> pd.DataFrame:
    """``allocate`` against ``linf-cvxpy`` on the layouts that used to fall off ``MAX_FACETS``: ArduSub's
    vectored-6DOF-90deg frame and a random 6 x 24 (normalised rows), with its exactness: the largest
    |u(T) - min(t*, 1)| over the calls, t* by HiGHS (:func:`allocators.exact.linf_lp`, an LP, not the map).
    """
    from allocators.exact import linf_lp, utilisation

    generic = np.random.default_rng(24).normal(size=(6, 24))
    layouts = {
        "vectored-6dof-90deg": VECTORED_6DOF_90DEG / np.abs(VECTORED_6DOF_90DEG).sum(axis=1, keepdims=True),
        "random-6x24": generic / np.abs(generic).sum(axis=1, keepdims=True),
    }
    records = []
    rng = np.random.default_rng(5)
    for name, b in layouts.items():
        linf = allocators.create("linf", b)
        demands = rng.uniform(-0.6, 0.6, size=(calls, b.shape[0]))
        start = time.perf_counter()
        linf.prepare()
        build = time.perf_counter() - start
        allocate = _median_us(linf.allocate, demands)
        cvxpy = _median_us(allocators.create("linf-cvxpy", b).allocate, demands[:cvxpy_calls])
        lower, upper = -np.ones(b.shape[1]), np.ones(b.shape[1])
        gap = max(
            abs(
                float(utilisation(linf.allocate(d).thrust, lower, upper))
                - min(linf_lp(b, d, lower, upper).t, 1.0)
            )
            for d in demands[:50]
        )
        records.append(
            {"layout": name, "tables_s": build, "allocate_us": allocate, "cvxpy_us": cvxpy,
             "allocate_speedup": cvxpy / allocate, "max_t_gap": gap}
        )  # fmt: skip
    return pd.DataFrame(records).set_index("layout")


def compiled_speed(calls: int = 20_000) -> pd.DataFrame:
    """``plan.thrust`` of ``linf`` with the compiled kernel against numpy in the same run, per core layout.

    ``numpy_plan_us`` is ``plan.thrust`` without numba (per-facet maps composed from the same tables, built
    as demands reach them); ``numpy_composed_us`` the composed maps of :class:`allocators.exact.ExactMap`
    built in full per weight vector (the previous numpy hot path, whose build costs what the tables
    avoid). Empty without numba.
    """
    from allocators import exact, kernel_map

    if not kernel_map.COMPILED:
        return pd.DataFrame()
    records = []
    rng = np.random.default_rng(6)
    for name, (effectiveness, bounds) in core_layouts().items():
        linf = allocators.create("linf", effectiveness, bounds=bounds)
        demands = rng.uniform(-0.6, 0.6, size=(calls, effectiveness.shape[0]))
        compiled = _median_us(linf.prepare().thrust, demands)
        kernel_map.COMPILED = False
        try:
            plain = allocators.create("linf", effectiveness, bounds=bounds).prepare()
            numpy_plan = _median_us(plain.thrust, demands[: calls // 10])
        finally:
            kernel_map.COMPILED = True
        composed = exact.ExactMap.build(effectiveness, None, linf.lower, linf.upper)
        numpy_composed = _median_us(composed.thrust, demands[: calls // 10])
        records.append(
            {"layout": name, "compiled_us": compiled, "numpy_plan_us": numpy_plan,
             "numpy_composed_us": numpy_composed, "speedup_vs_numpy": numpy_plan / compiled,
             "speedup_vs_composed": numpy_composed / compiled}
        )  # fmt: skip
    return pd.DataFrame(records).set_index("layout")


def helix_knowledge_cost(duration: float | None = None) -> dict[str, float]:
    """CPU seconds of the Heavy's 60 s helix with ``linf`` under true and under estimated fault knowledge
    (the estimated weights move continuously: a re-plan each time they change), their ratio, and the
    seconds each run spent in ``allocate`` (its summed ``solve_time``). A 1 s run of each first loads the
    compiled kernel and the tables, which would otherwise be charged to whichever run comes first."""
    from closedloop import simulate

    for knowledge in ("true", "estimated"):
        simulate("helix", allocator="linf", fault_knowledge=knowledge, duration=1.0)
    cpu, solve = {}, {}
    for knowledge in ("true", "estimated"):
        start = time.process_time()
        run = simulate("helix", allocator="linf", fault_knowledge=knowledge, duration=duration)
        cpu[knowledge] = time.process_time() - start
        solve[knowledge] = float(run["solve_time"].sum())
    return {
        "true_s": cpu["true"],
        "estimated_s": cpu["estimated"],
        "ratio": cpu["estimated"] / cpu["true"],
        "true_allocate_s": solve["true"],
        "estimated_allocate_s": solve["estimated"],
    }


def targets_markdown(
    core: pd.DataFrame,
    weights: Mapping[str, float],
    large: pd.DataFrame,
    compiled: pd.DataFrame,
    helix: Mapping[str, float] | None,
) -> str:
    """Issue 15's target table with this run's measurements (ratios within the run)."""
    six = [name for name in ("vectored-eight", "generic-6x8") if name in core.index]
    lines = ["| measure | this run | target |", "| --- | --- | --- |"]
    lines.append(
        f"| fresh-weights `prepare` on the Heavy, vs one `linf-cvxpy` call | "
        f"{weights['cvxpy_us'] / weights['prepare_us']:.0f}x faster ({weights['prepare_us']:.0f} µs) | "
        f"at least 50x faster |"
    )
    speedups = " / ".join(
        f"{core['allocate_speedup'][name]:.0f}x" for name in ["odin", *six, "bluerov2-heavy"]
    )
    lines.append(
        f"| `allocate()` vs `linf-cvxpy`, Odin / {' / '.join(six)} / Heavy | {speedups} | ≥ 1000x on each |"
    )
    big = " / ".join(
        f"{row.allocate_speedup:.0f}x (t* gap {row.max_t_gap:.0e})" for _, row in large.iterrows()
    )
    lines.append(
        f"| `allocate()` on {' / '.join(map(str, large.index))}, vs `linf-cvxpy` | {big} | "
        "≥ 50x, exact to 1e-9 |"
    )
    if len(compiled):
        ratio = " / ".join(
            f"{row.speedup_vs_numpy:.1f}x ({row.speedup_vs_composed:.1f}x vs ExactMap)"
            for _, row in compiled.iterrows()
        )
        lines.append(
            f"| `plan.thrust`, compiled vs numpy, {' / '.join(map(str, compiled.index))} | {ratio} | "
            "≥ 5x faster |"
        )
    else:
        lines.append("| `plan.thrust`, compiled vs numpy | numba not installed | ≥ 5x faster |")
    batched = ["odin", *six, "bluerov2-heavy"]  # the Heavy is a 6 x 8 layout too
    rates = " / ".join(
        f"{core['per_s_1e+06'][name]:.2g} ({core['cpu_per_s_1e+06'][name]:.2g} per CPU s)"
        for name in batched
        if "per_s_1e+06" in core
    )
    lines.append(
        f"| `allocate_many` at N = 1e6, {' / '.join(batched)} [rows/s] | {rates} | ≥ 2e7 / ≥ 5e6 (6 x 8) |"
    )
    lines.append(
        f"| `allocate_many` with per-row weights, Heavy, N = 1e5 [rows/s] | {weights['per_row_per_s']:.2g} "
        f"({weights['per_row_cpu_per_s']:.2g} per CPU s) | ≥ 5e5 |"
    )
    if helix is not None:
        lines.append(
            f"| 60 s Heavy helix, estimated vs true fault knowledge, linf, CPU | {helix['ratio']:.2f}x "
            f"({helix['estimated_s']:.1f} s / {helix['true_s']:.1f} s; in `allocate`: "
            f"{helix.get('estimated_allocate_s', np.nan):.2f} s / "
            f"{helix.get('true_allocate_s', np.nan):.2f} s)"
            " | ≤ 1.2x |"
        )
    lines.append(
        f"| peak extra memory at N = 1e6 [MB] | {' / '.join(f'{v:.0f}' for v in core['peak_MB'])} | < 1 GB |"
    )
    return "\n".join(lines)


def conditions() -> str:
    """The machine's state, printed with the tables: load averages (1, 5, 15 min), the CPUs this process
    may use and the threads a large compiled batch is spread over (allocators.kernel_numba.threads)."""
    from allocators import kernel_numba

    load = " / ".join(f"{value:.1f}" for value in os.getloadavg())
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    spread = kernel_numba.threads() if kernel_numba.AVAILABLE else "numba not installed"
    return f"load average (1 / 5 / 15 min) {load}; CPUs {cpus}; batch threads {spread}"


def targets() -> dict[str, Any]:
    """Issue 15's measures, printed: the core's table and the targets table (one run), with the
    machine's :func:`conditions` before and after."""
    print(f"before: {conditions()}\n")
    core = core_speed()
    weights_table = weights_speed()
    large = large_layout_speed()
    compiled = compiled_speed()
    helix = helix_knowledge_cost()
    with pd.option_context(
        "display.float_format", "{:.3g}".format, "display.width", 200, "display.max_columns", 20
    ):
        print(f"allocation core (linf, healthy weights; times in µs, throughput in rows/s)\n{core.T}\n")
        print(core_markdown(core))
        print(f"\nlayouts beyond the old MAX_FACETS\n{large}\n\nplan.thrust compiled vs numpy\n{compiled}\n")
        print(targets_markdown(core, weights_table, large, compiled, helix))
    print(f"\nafter: {conditions()}")
    return {"core": core, "large": large, "compiled": compiled}


def main(per_call: int = 500, batch: int = 100_000) -> Mapping[str, pd.DataFrame]:
    """Odin under Table 2's faults W = diag(1, 3/4, 1/2, 1): per-call and batch tables, printed; then
    :func:`targets`."""
    weights = np.array([1.0, 0.75, 0.5, 1.0])
    calls = allocator_speed(
        ["linf-cvxpy", "casadi", "casadi-qp", "direct", "qp", "qp-osqp", "qp-osqp-warm"],
        odin_demands(per_call, weights),
        weights,
    )
    many = odin_demands(batch, weights, seed=1)
    rowwise = np.random.default_rng(2).uniform(0.3, 1.0, size=(batch, 4))
    batches = pd.concat(
        [
            batch_speed(["linf"], many, weights).rename(index={"linf": "linf (one weight vector)"}),
            batch_speed(["linf"], many, rowwise).rename(index={"linf": "linf (weights per row)"}),
        ]
    )
    with pd.option_context(
        "display.float_format", "{:.3g}".format, "display.width", 200, "display.max_columns", 20
    ):
        print(f"Odin, W = diag({weights.tolist()}), {per_call} attainable demands x 3 calls each\n{calls}\n")
        print(f"allocate_many, {batch} demands\n{batches}\n")
    return {"per_call": calls, "batch": batches, **targets()}


if __name__ == "__main__":
    import sys

    targets() if sys.argv[1:] == ["--targets"] else main()
