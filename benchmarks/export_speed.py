"""The exported C map against ``plan.thrust`` from Python, in one run, on the BlueROV2 Heavy.

The C files are made the way a user makes them, by ``auv-alloc export --vehicle bluerov2-heavy --allocator
linf --format c`` (run as a subprocess: the benchmarks sit below the application and do not import it),
compiled with the system's C compiler (``gcc -std=c99 -O2``, portable: the speed-up is stated for it;
and again with ``-march=native``, this machine's own instruction set, reported beside it), and timed by
their own harness (``time IN REPEATS``: mean nanoseconds per call over every demand, ``REPEATS``
passes). ``plan.thrust`` is timed on the same demands from Python, one call at a time, as a control loop
calls it: the baseline is the ``plan.thrust`` a user gets with ``[all]`` installed (the numba kernel,
:data:`allocators.kernel_map.COMPILED`), and the numpy path's (numba absent) is reported beside it. All
are CPU times (the process's CPU clock; ``time.process_time`` in Python), so the time a process spends
preempted on a shared machine counts for none, and each is the best of ``ROUNDS`` rounds that take
their turns (a Python pass, then each build's run), so a burst of load on the shared machine falls on
all of them alike. The harness also maps the demands once (``eval``) and the largest difference from
``plan.thrust`` is reported, so the speed is that of the same answers.

Demands: 20000 on uniform random directions at 0.2-3x the attainable boundary (seed 0).

    python -m benchmarks.export_speed
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

import allocators
from allocators import kernel_map
from plant import vehicles

VEHICLE = "bluerov2-heavy"
VARIANTS = (("f64", "C double"), ("f32", "C float"))
COUNT = 20_000
SEED = 0
ROUNDS = 5


def heavy_demands(count: int = COUNT, seed: int = SEED) -> tuple[np.ndarray, allocators.Plan]:
    """(demands (count, 6), the Heavy's linf plan): directions uniform on the sphere, at 0.2-3x t* = 1."""
    vehicle = vehicles.get(VEHICLE)
    gauge = allocators.attainable(vehicle.effectiveness, bounds=vehicle.bounds)
    rng = np.random.default_rng(seed)
    directions = rng.normal(size=(count, vehicle.effectiveness.shape[0]))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    demands = directions * (rng.uniform(0.2, 3.0, size=count) / np.asarray(gauge.gauge(directions)))[:, None]
    plan = allocators.create("linf", vehicle.effectiveness, bounds=vehicle.bounds).prepare()
    return demands, plan


def numpy_plan() -> allocators.Plan:
    """The Heavy's linf plan on the numpy path, as without numba (the plan keeps the path it was made on)."""
    vehicle = vehicles.get(VEHICLE)
    compiled, kernel_map.COMPILED = kernel_map.COMPILED, False
    try:
        return allocators.create("linf", vehicle.effectiveness, bounds=vehicle.bounds).prepare()
    finally:
        kernel_map.COMPILED = compiled


def python_ns_per_call(plan: allocators.Plan, demands: np.ndarray) -> float:
    """One pass of ``plan.thrust`` over every demand, in CPU ns per call."""
    rows = list(demands)
    start = time.process_time()
    for demand in rows:
        plan.thrust(demand)
    return float((time.process_time() - start) / len(rows) * 1e9)


def exported_files(folder: Path) -> None:
    """Run ``auv-alloc export`` for the Heavy into ``folder``."""
    command = [sys.executable, "-m", "auv_alloc", "export", "--vehicle", VEHICLE, "--allocator", "linf"]
    subprocess.run([*command, "--format", "c", "--out", str(folder)], check=True, capture_output=True)


#: The builds timed: portable -O2 (what the tests compile), and -O2 for this machine's own instruction set
#: (-march=native: FMA and AVX where the CPU has them), as a user builds for the vehicle's processor.
FLAGS = {"": ("-O2",), ", -march=native": ("-O2", "-march=native")}


def compiled(folder: Path, suffix: str, flags: tuple[str, ...] = ("-O2",)) -> Path:
    """The harness of the ``suffix`` (f64 or f32) build, compiled with gcc ``flags``."""
    prefix = f"{VEHICLE.replace('-', '_')}_linf_{suffix}"
    program = folder / f"{prefix}_harness{len(flags)}"
    sources = [str(folder / f"{prefix}_harness.c"), str(folder / f"{prefix}.c")]
    subprocess.run([_compiler(), "-std=c99", *flags, "-o", str(program), *sources], check=True)
    return program


def _compiler() -> str:
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        raise RuntimeError("no C compiler (gcc or cc) on PATH")
    return compiler


def export_speed(count: int = COUNT, repeats: int = 20, rounds: int = ROUNDS) -> pd.DataFrame:
    """One row per implementation: ns per call (best of ``rounds``), the speed-up over ``plan.thrust``
    (the default path: numba where installed) and the largest |thrust - plan.thrust| over the demands."""
    demands, plan = heavy_demands(count)
    expected = np.array([plan.thrust(demand) for demand in demands])
    plans = {"plan.thrust (Python)": plan}
    if kernel_map.COMPILED:
        plans = {"plan.thrust (Python, numba kernel)": plan, "plan.thrust (Python, numpy)": numpy_plan()}
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        exported_files(folder)
        data = folder / "demands.bin"
        data.write_bytes(np.ascontiguousarray(demands).tobytes())
        builds = {
            f"{label}{name}": compiled(folder, s, f) for name, f in FLAGS.items() for s, label in VARIANTS
        }
        difference = {label: 0.0 for label in plans}
        for label, other in plans.items():
            thrust = np.array([other.thrust(demand) for demand in demands])
            difference[label] = float(np.abs(thrust - expected).max())
        for label, program in builds.items():
            subprocess.run([str(program), "eval", str(data), str(folder / "out.bin")], check=True)
            thrust = np.fromfile(folder / "out.bin").reshape(expected.shape)
            difference[label] = float(np.abs(thrust - expected).max())
        times: dict[str, list[float]] = {label: [] for label in [*plans, *builds]}
        for _ in range(rounds):
            for label, other in plans.items():
                times[label].append(python_ns_per_call(other, demands))
            for label, program in builds.items():
                timing = [str(program), "time", str(data), str(repeats)]
                times[label].append(
                    float(subprocess.run(timing, check=True, capture_output=True, text=True).stdout)
                )
    table = pd.DataFrame(
        [
            {"implementation": label, "ns_per_call": min(ns), "max_difference": difference[label]}
            for label, ns in times.items()
        ]
    ).set_index("implementation")
    table["speedup"] = table["ns_per_call"].iloc[0] / table["ns_per_call"]
    return table


def main() -> pd.DataFrame:
    """Print the table (the README's figure comes from it)."""
    version = subprocess.run([_compiler(), "--version"], capture_output=True, text=True).stdout.splitlines()[
        0
    ]
    table = export_speed()
    print(
        f"{VEHICLE}, {COUNT} demands at 0.2-3x the attainable boundary (seed {SEED}); {version}, -std=c99 -O2"
        f" (portable; -march=native: this machine's instruction set); CPU time, best of {ROUNDS} rounds;"
        " speedup over the first row"
    )
    print(table.to_string(float_format=lambda value: f"{value:.3g}"))
    return table


if __name__ == "__main__":
    main()
