"""Closed-loop runs as data, for every vehicle: a :class:`RunSpec`, and the functions that run them.

* :class:`RunSpec`: one run of a figure or a study, its legend label and the arguments of
  :func:`closedloop.simulate` (the same on every vehicle);
* :func:`simulate_run` / :func:`simulate_runs`: run them, in a process pool when ``jobs > 1`` (the
  costliest first, :func:`expected_cost`);
* :func:`by_label`, :func:`slug`: label -> run, and a file-safe name for a label.

Runs are deterministic (``closedloop.simulate`` seeded by ``RunSpec.seed``, 0 by default), so the pool
changes the wall time only.
"""

from __future__ import annotations

import multiprocessing
import re
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import pandas as pd
from tqdm import tqdm

from benchmarks.runner import worker_count
from closedloop import scenarios, simulate
from plant.vehicles import Vehicle


@dataclass(frozen=True)
class RunSpec:
    """One closed-loop run: its legend label and the arguments of :func:`closedloop.simulate`."""

    scenario: str
    label: str
    allocator: str
    controller: str = "cascaded"
    fault_knowledge: str = "true"
    rate_box: bool = False
    duration: float | None = None  # None: the scenario's own
    vehicle: str | Vehicle | None = None  # None: the scenario's own; a Vehicle, e.g. from a vehicle file
    conditions: str | None = None  # None: ideal
    seed: int = 0  # seeds every random source of the run (closedloop.simulate)

    @property
    def accommodating(self) -> bool:
        """Whether the allocator is told anything about the faults (``fault_knowledge`` not ``"none"``)."""
        return self.fault_knowledge != "none"


def simulate_run(spec: RunSpec) -> pd.DataFrame:
    """:func:`closedloop.simulate` of ``spec``; ``attrs`` also get its ``label`` and ``wall_time`` [s]."""
    start = time.perf_counter()
    run = simulate(
        spec.scenario,
        vehicle=spec.vehicle,
        allocator=spec.allocator,
        controller=spec.controller,
        conditions=spec.conditions,
        fault_knowledge=spec.fault_knowledge,
        duration=spec.duration,
        rate_box=spec.rate_box,
        seed=spec.seed,
    )
    run.attrs.update(label=spec.label, wall_time=time.perf_counter() - start)
    return run


def expected_cost(spec: RunSpec) -> float:
    """A rough relative cost of ``spec``, to start the longest runs first in a pool.

    With the rate box, ``linf`` and ``hybrid`` solve the exact LP in the box every step (several times
    slower than their closed forms); otherwise runs cost about their simulated duration.
    """
    seconds = spec.duration or scenarios.get(spec.scenario).duration
    return seconds * (5.0 if spec.rate_box and spec.allocator in ("linf", "hybrid") else 1.0)


def simulate_runs(
    specs: Sequence[RunSpec], jobs: int | None = None, *, progress: bool = False
) -> list[pd.DataFrame]:
    """Every run of ``specs``, in order; on ``jobs`` worker processes (default: all cores; 1: here).

    ``progress`` shows a bar on stderr, one tick per finished run.
    """
    workers = min(worker_count(jobs), len(specs))
    with tqdm(total=len(specs), desc="closed-loop runs", unit="run", disable=not progress) as bar:
        if workers <= 1:
            runs = []
            for spec in specs:
                runs.append(simulate_run(spec))
                bar.update()
            return runs
        context = multiprocessing.get_context("forkserver")  # as benchmarks.runner: clean workers
        with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
            order = sorted(range(len(specs)), key=lambda i: -expected_cost(specs[i]))
            futures = {i: pool.submit(simulate_run, specs[i]) for i in order}
            for _ in as_completed(futures.values()):
                bar.update()
            return [futures[i].result() for i in range(len(specs))]


def by_label(specs: Sequence[RunSpec], runs: Sequence[pd.DataFrame]) -> dict[str, pd.DataFrame]:
    """label -> run, in the order of ``specs`` (the legend order of the figures)."""
    return {spec.label: run for spec, run in zip(specs, runs, strict=True)}


def slug(label: str) -> str:
    """A file-safe name for a run label: ``"with FA (linf), rate box"`` -> ``"with-fa-linf-rate-box"``."""
    return re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-")
