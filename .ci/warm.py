"""Compile once before the tests: numba's kernels (cached on disk beside their modules) and the closed
loop's C models (cached in ``$AUV_ALLOC_CACHE`` or ``~/.cache/auv-alloc``), so that pytest's workers load
them instead of each compiling its own copy at the same time. ``.ci/run`` starts it in the background
while ruff and mypy run. Nothing here is a test: the suite checks every answer these calls give.
"""

from __future__ import annotations

import time

import numpy as np

import allocators
from allocators import kernel_numba
from benchmarks.campaign import EXCITATION
from closedloop import simulate
from plant import vehicles


def allocation_kernels() -> None:
    """``linf``'s compiled paths on Odin and the Heavy: one call, a batch through the tables and through
    the composed tree, per-row weights, a fresh weight vector's plan."""
    rng = np.random.default_rng(0)
    for name in ("odin", "bluerov2-heavy"):
        vehicle = vehicles.get(name)
        b, bounds = vehicle.effectiveness, vehicle.bounds
        k, m = b.shape
        linf = allocators.create("linf", b, bounds=bounds)
        demands = rng.uniform(-0.6, 0.6, size=(5000, k))
        linf.allocate(demands[0])
        linf.allocate_many(demands[:10])
        linf.allocate_many(demands)
        linf.allocate_many(demands[:200], rng.uniform(0.2, 1.0, size=(200, m)))
        linf.prepare(rng.uniform(0.2, 1.0, size=m)).thrust(demands[0])


def closed_loops() -> None:
    """A short run per vehicle with each estimator (the observer's and the fault estimator's kernels, and
    each vehicle's C model)."""
    for scenario in ("circle", "helix"):
        vehicle = "odin" if scenario == "circle" else "bluerov2-heavy"
        simulate(scenario, duration=0.2, conditions="lab-tank", fault_knowledge="estimated")
        simulate(
            scenario,
            duration=0.2,
            conditions="harbour",
            fault_knowledge="identified",
            excitation=EXCITATION[vehicle],
        )


if __name__ == "__main__":
    start = time.perf_counter()
    if kernel_numba.AVAILABLE:
        allocation_kernels()
    closed_loops()
    print(f"warm-up: compiled in {time.perf_counter() - start:.0f} s")
