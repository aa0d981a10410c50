"""How fast is the closed loop? A 30 s circle (Sec. 5.1) at dt = 0.01 s, 3000 steps, per allocator.

``closedloop_speed()`` runs the same scenario with each allocator (best of ``repeats``) and returns one
row per allocator: wall time of ``simulate``, slowdown against ``linf`` measured in the same process,
and where the time goes: ``solve`` is what ``Allocator.allocate`` times itself (the method's own
solve and the bound guard, summed over the best run), ``allocate`` the full public call replayed over
that run's demands (best of ``repeats``; adds input validation and building the ``Allocation``), and
``loop`` = run - solve, everything else in that same run (controller, RK4 plant, the allocator's input
checks and bookkeeping, the DataFrame). Allocators that do not import in this tree are
reported as unavailable instead of failing the run.

``heavy_speed()`` does the same for the BlueROV2 Heavy in 6 DOF: a 60 s helix at dt = 0.01 s (100 Hz,
6000 steps, ``cascaded``, RK4, thruster dynamics in the plant) through ``linf``, ``qp`` and ``hybrid``,
each without and with the per-call rate-limit box, and ``ratio_vs_linf`` against the ``linf`` run
without the box, measured in the same process. The target is ``linf`` under 2 s.

``conditions_speed()`` measures what the realistic conditions cost on the Heavy: the same 60 s helix under
``ideal`` with the true weights, and under ``harbour`` (sensors and EKF, current, quadratic drag, the
conditions' thrusters) with estimated faults, per allocator, in one process; the target is a harbour /
ideal CPU ratio of at most 2. ``knowledge_speed()`` times the ideal helix with estimated against true
weights (issue 15's target 1.2): the fault estimator and the allocator's re-plans on its changing
estimates. ``against(tree)`` times the ideal 60 s helix in this tree and in another checkout (``tree``
first on ``PYTHONPATH``, a fresh interpreter each, interleaved, best of ``repeats``), for "no slower
than main".

    python -m benchmarks.closedloop_speed                       # Odin's and the Heavy's tables
    python -m benchmarks.closedloop_speed heavy                 # the 6-DOF one only
    python -m benchmarks.closedloop_speed conditions            # harbour + estimated vs ideal
    python -m benchmarks.closedloop_speed knowledge             # ideal: estimated vs true weights
    python -m benchmarks.closedloop_speed against /work/main    # the ideal helix, this tree vs another
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd

import allocators
from closedloop import simulate
from closedloop.schema import Columns

ALLOCATORS = ("linf", "hybrid", "linf-cvxpy", "pinv")


def _replay(name: str, run: pd.DataFrame) -> float:
    """Seconds for ``allocate`` over every demand and known weight vector of ``run``, fresh allocator."""
    method = allocators.create(name)
    schema = Columns.of(run)
    demands = run[list(schema.force("demand"))].to_numpy()
    weights = run[list(schema.per_thruster("known_weight"))].to_numpy()
    start = time.perf_counter()
    for tau, w in zip(demands, weights, strict=True):
        method.allocate(tau, w)
    return time.perf_counter() - start


def closedloop_speed(
    names: Sequence[str] = ALLOCATORS, scenario: str = "circle", dt: float = 0.01, repeats: int = 3
) -> pd.DataFrame:
    """One row per allocator: seconds per run and per step, slowdown vs ``linf``, time breakdown."""
    rows = []
    for name in names:
        try:
            allocators.create(name)
        except ImportError as exc:
            rows.append({"allocator": name, "available": False, "note": str(exc)})
            continue
        timed = []
        for _ in range(repeats):
            start = time.perf_counter()
            candidate = simulate(scenario, allocator=name, dt=dt)
            timed.append((time.perf_counter() - start, candidate))
        best, run = min(timed, key=lambda pair: pair[0])
        solve = float(run["solve_time"].sum())
        allocate = min(_replay(name, run) for _ in range(repeats))
        rows.append(
            {
                "allocator": name,
                "available": True,
                "steps": len(run),
                "run_s": best,
                "per_step_us": 1e6 * best / len(run),
                "solve_s": solve,
                "allocate_s": allocate,
                "loop_s": best - solve,
                "rms_position_error": float(np.sqrt(np.mean(run["e_pos"][run["t"] >= 10.0] ** 2))),
                "note": "",
            }
        )
    table = pd.DataFrame(rows).set_index("allocator")
    if "linf" in table.index and table.loc["linf", "available"]:
        table["slowdown_vs_linf"] = table["run_s"] / table["run_s"].loc["linf"]
    return table


#: The 6-DOF allocators ``heavy_speed`` times, ``linf`` first (the reference of the ratios).
HEAVY_ALLOCATORS = ("linf", "qp", "hybrid")


def heavy_speed(
    names: Sequence[str] = HEAVY_ALLOCATORS,
    scenario: str = "helix",
    dt: float = 0.01,
    repeats: int = 3,
    rate_box: Sequence[bool] = (False, True),
    duration: float | None = None,
) -> pd.DataFrame:
    """One row per (allocator, rate box): best-of-``repeats`` seconds per 6-DOF run, the share spent in
    ``Allocator.allocate`` (``solve_s``) and everything else (``loop_s``: controller, RK4, thruster
    dynamics, bookkeeping), and ``ratio_vs_linf`` against ``linf`` without the box. ``duration``
    shortens the run (default: the scenario's 60 s)."""
    rows: list[dict[str, Any]] = []
    for box in rate_box:
        for name in names:
            timed = []
            for _ in range(repeats):
                start = time.perf_counter()
                candidate = simulate(scenario, allocator=name, dt=dt, rate_box=box, duration=duration)
                timed.append((time.perf_counter() - start, candidate))
            best, run = min(timed, key=lambda pair: pair[0])
            solve = float(run["solve_time"].sum())
            rows.append(
                {
                    "allocator": name,
                    "rate_box": box,
                    "steps": len(run),
                    "run_s": best,
                    "per_step_us": 1e6 * best / len(run),
                    "solve_s": solve,
                    "loop_s": best - solve,
                    "max_position_error_after_10s": float(run["e_pos"][run["t"] >= 10.0].max()),
                }
            )
    table = pd.DataFrame(rows).set_index(["allocator", "rate_box"])
    reference = [row["run_s"] for row in rows if row["allocator"] == "linf" and not row["rate_box"]]
    if reference:
        table["ratio_vs_linf"] = table["run_s"] / reference[0]
    return table


def conditions_speed(
    names: Sequence[str] = ("qp", "linf"),
    scenario: str = "helix",
    repeats: int = 2,
    duration: float | None = None,
) -> pd.DataFrame:
    """Per allocator: CPU seconds (``time.process_time``, best of ``repeats``) of ``scenario`` under ideal
    conditions with the true weights and under ``harbour`` with estimated faults, and their ratio."""
    rows = []
    for name in names:
        cpu = {}
        for label, conditions, knowledge in (("ideal", "ideal", "true"), ("harbour", "harbour", "estimated")):
            best = float("inf")
            for _ in range(repeats):
                start = time.process_time()
                simulate(
                    scenario,
                    allocator=name,
                    conditions=conditions,
                    fault_knowledge=knowledge,
                    duration=duration,
                )
                best = min(best, time.process_time() - start)
            cpu[label] = best
        rows.append({"allocator": name, **{f"{k}_cpu_s": v for k, v in cpu.items()}})
        rows[-1]["harbour_over_ideal"] = cpu["harbour"] / cpu["ideal"]
    return pd.DataFrame(rows).set_index("allocator")


def knowledge_speed(
    names: Sequence[str] = ("linf",), scenario: str = "helix", repeats: int = 2, duration: float | None = None
) -> pd.DataFrame:
    """Per allocator: CPU seconds (best of ``repeats``) of ``scenario`` under ideal conditions with the true
    weights and with estimated ones (the fault estimator's cost, and the re-plans its estimates cause),
    and their ratio; issue 15's target is at most 1.2."""
    rows = []
    for name in names:
        cpu = {}
        for knowledge in ("true", "estimated"):
            best = float("inf")
            for _ in range(repeats):
                start = time.process_time()
                simulate(scenario, allocator=name, fault_knowledge=knowledge, duration=duration)
                best = min(best, time.process_time() - start)
            cpu[knowledge] = best
        rows.append({"allocator": name, "true_cpu_s": cpu["true"], "estimated_cpu_s": cpu["estimated"]})
        rows[-1]["estimated_over_true"] = cpu["estimated"] / cpu["true"]
    return pd.DataFrame(rows).set_index("allocator")


#: What :func:`against` runs in each tree: the ideal 60 s helix through linf, printing its CPU seconds.
_HELIX = (
    "import time; from closedloop import simulate; t = time.process_time(); "
    "simulate('helix', allocator='linf'); print(time.process_time() - t)"
)


def against(tree: str, repeats: int = 3) -> pd.DataFrame:
    """CPU seconds of the ideal 60 s helix (``linf``) in this tree and in ``tree``, interleaved, best of
    ``repeats``, each in a fresh interpreter with its tree first on ``PYTHONPATH``."""
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    best = {"this tree": float("inf"), tree: float("inf")}
    for _ in range(repeats):
        for label, root in (("this tree", here), (tree, tree)):
            environment = {**os.environ, "PYTHONPATH": root}
            done = subprocess.run(
                [sys.executable, "-c", _HELIX], env=environment, capture_output=True, text=True, check=True
            )
            best[label] = min(best[label], float(done.stdout.strip().splitlines()[-1]))
    table = pd.DataFrame({"cpu_s": best})
    table["ratio_vs_this_tree"] = table["cpu_s"] / best["this tree"]
    return table


def _load(when: str) -> str:
    """The machine's load average, printed with each table: CPU ratios from a loaded machine are noisier."""
    one, five, fifteen = os.getloadavg()
    cpus = os.cpu_count()
    return f"load average {when} (1, 5, 15 min): {one:.2f}, {five:.2f}, {fifteen:.2f} on {cpus} CPUs"


if __name__ == "__main__":
    with pd.option_context(
        "display.width",
        250,
        "display.max_columns",
        20,
        "display.max_colwidth",
        50,
        "display.float_format",
        "{:.4g}".format,
    ):
        which = sys.argv[1:] or ["odin", "heavy"]
        tables = {
            "odin": closedloop_speed,
            "heavy": heavy_speed,
            "conditions": conditions_speed,
            "knowledge": knowledge_speed,
        }
        for name in which:
            if name == "against":
                print(_load("before"))
                print(against(which[which.index(name) + 1]))
            elif name in tables:
                print(_load("before"))
                print(tables[name]())
            else:
                continue
            print(_load("after"))
