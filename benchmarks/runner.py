"""Run allocators over a case set: one row per (allocator, case), on all cores or a Dask cluster.

The work is cut into chunks, one per (allocator, layout, fault), so a worker builds its allocator once
and solves every demand of that chunk with it, the way a vehicle would between two fault changes. A
failing allocator or case never stops the sweep: its rows carry the exception in ``error``. With a
``results_dir`` each finished chunk is written at once, atomically (:mod:`benchmarks.atomic`), to
``results_dir/chunks/<key>.csv``, with its SHA-256 beside it (``<key>.csv.sha256``); a rerun with
``resume=True`` reads the chunks already there instead of computing them, after checking each
(:func:`read_chunk`: it still has its checksum, parses, has the columns of a result and exactly its
chunk's cases in order); a corrupt, truncated, header-only or changed chunk (a single changed digit
included) is named in a :class:`ResumeWarning` and recomputed. A chunk's key hashes its allocator
options and cases, so a changed case set is never mistaken for a finished one. Pool workers die with
the sweep (:mod:`benchmarks.workers`).

Recorded per row: ``thrust``, ``achieved`` = B W T (Eq. 16), ``residual`` = max_j |tau_j - achieved_j|,
``magnitude_error`` = |tau - achieved| / |tau|, ``direction_error_deg`` (the angle between tau and
achieved, undefined where either is zero), ``thrust_linf`` and ``thrust_l2``, ``bound_violation`` =
max(0, ||T||_inf - 1), the allocator's ``feasible`` and ``status``, ``rescue`` (the label of
:class:`allocators.Rescue`: ``none`` when the method answered itself, else why the safety net answered
in its place; empty for a row that raised), the timings of the ``allocate`` call (:data:`TIMINGS`) and from
the case its ``linf_optimum`` t* and whether it is ``attainable`` (t* <= 1).

Timings, each in seconds, of one ``allocate`` call: ``solve_time``, what the allocator reports (its own
wall-clock span of the solve, inside the call); ``cpu_time``, the CPU time the process spent in the whole
call (``time.process_time_ns`` before and after it); ``wall_time``, the wall-clock time of the same span
(``time.perf_counter_ns``). The CPU time is the process's, not the calling thread's
(``time.thread_time_ns``), so work a solver hands to threads of its own is counted (a threaded BLAS or
solver); nothing else runs in a benchmark worker while it allocates. A wait for a core on a shared
machine counts in ``wall_time`` and ``solve_time`` but not in ``cpu_time``: the runtime box plot
(:func:`benchmarks.plots.draw_runtime`) draws ``cpu_time``.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import re
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from concurrent.futures import as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import pandas as pd
from tqdm import tqdm

import allocators
from allocators.base import Allocation
from allocators.errors import SolverUnavailableError
from benchmarks import atomic
from benchmarks.cases import Case, CaseSet, Layout
from benchmarks.workers import pool, worker_count

__all__ = ["Chunk", "ResumeWarning", "Sweep", "chunks_for", "read_chunk", "run", "worker_count"]

IDENTITY: tuple[str, ...] = ("allocator", "case_id", "layout", "fault", "kind", "attainable", "linf_optimum")
OUTCOME: tuple[str, ...] = ("feasible", "rescue", "status", "error")
#: The timing columns [s] (module docstring): the allocator's own, the call's CPU and wall-clock time.
TIMINGS: tuple[str, ...] = ("solve_time", "cpu_time", "wall_time")
MEASUREMENTS: tuple[str, ...] = (
    *TIMINGS,
    "residual",
    "magnitude_error",
    "direction_error_deg",
    "thrust_linf",
    "thrust_l2",
    "bound_violation",
)
#: The columns of every result row, in order; the vector columns (demand_1 .. achieved_k) follow them.
COLUMNS: tuple[str, ...] = IDENTITY + OUTCOME + MEASUREMENTS
VECTORS: tuple[str, ...] = ("demand", "weights", "thrust", "achieved")


@dataclass(frozen=True)
class Chunk:
    """One allocator on every case of one (layout, fault): the unit of work and of resumption."""

    allocator: str
    layout: Layout
    fault: str
    cases: tuple[Case, ...]
    options: tuple[tuple[str, Any], ...] = ()
    warmup: bool = True

    @property
    def key(self) -> str:
        """A file-safe name that changes whenever the allocator, its options or the cases change."""
        content = repr((self.allocator, self.options, self.layout.effectiveness.tolist(), self.cases))
        digest = hashlib.sha1(content.encode()).hexdigest()[:12]
        return re.sub(
            r"[^A-Za-z0-9._-]", "_", f"{self.allocator}--{self.layout.name}--{self.fault}--{digest}"
        )


@dataclass(frozen=True)
class Sweep:
    """A finished sweep: all rows, which chunks were computed now or read back, and which files on disk
    were not a valid chunk (``rejected``, then recomputed)."""

    results: pd.DataFrame
    computed: tuple[str, ...]
    reused: tuple[str, ...]
    rejected: tuple[str, ...] = ()


class ResumeWarning(UserWarning):
    """A result file found on resume was not valid (named in the message) and is recomputed."""


class CorruptResultError(ValueError):
    """A result file on disk does not hold what it should (the message names the file and why)."""


def measure(case: Case, allocation: Allocation, cpu_time: float, wall_time: float) -> dict[str, Any]:
    """The result row of one allocation (see the module docstring for the definitions); ``cpu_time``
    and ``wall_time`` [s] of the call that made it, as :func:`timed` measures them."""
    tau, achieved, thrust = allocation.demand, allocation.achieved, allocation.thrust
    size, reach = float(np.linalg.norm(tau)), float(np.linalg.norm(achieved))
    miss = float(np.linalg.norm(tau - achieved))
    if size > 0.0 and reach > 0.0:  # Kahan's angle formula: accurate for tiny angles too
        u, v = tau / size, achieved / reach
        direction = float(np.degrees(2.0 * np.arctan2(np.linalg.norm(u - v), np.linalg.norm(u + v))))
    else:
        direction = np.nan
    linf = float(np.max(np.abs(thrust), initial=0.0))
    row = _identity(allocation.method, case)
    row.update(
        feasible=allocation.feasible,
        rescue=allocation.rescue.label,
        status=allocation.status,
        error="",
        solve_time=allocation.solve_time,
        cpu_time=cpu_time,
        wall_time=wall_time,
        residual=float(np.max(np.abs(tau - achieved), initial=0.0)),
        magnitude_error=miss / size if size > 0.0 else miss,
        direction_error_deg=direction,
        thrust_linf=linf,
        thrust_l2=float(np.linalg.norm(thrust)),
        bound_violation=max(0.0, linf - 1.0),
    )
    row.update(_vectors(case, thrust, achieved))
    return row


def failure(allocator: str, case: Case, exc: BaseException) -> dict[str, Any]:
    """The row of a case that raised: its identity, the exception text, no measurements."""
    row = _identity(allocator, case)
    row.update(feasible=False, rescue="", status="", error=f"{type(exc).__name__}: {exc}")
    row.update(dict.fromkeys(MEASUREMENTS, np.nan))
    nan_thrust, nan_achieved = np.full(len(case.weights), np.nan), np.full(len(case.demand), np.nan)
    row.update(_vectors(case, nan_thrust, nan_achieved))
    return row


def _identity(allocator: str, case: Case) -> dict[str, Any]:
    return {
        "allocator": allocator,
        "case_id": case.id,
        "layout": case.layout,
        "fault": case.fault,
        "kind": case.kind,
        "attainable": case.attainable,
        "linf_optimum": case.linf_optimum,
    }


def _vectors(case: Case, thrust: np.ndarray, achieved: np.ndarray) -> dict[str, float]:
    values = {"demand": case.demand, "weights": case.weights, "thrust": thrust, "achieved": achieved}
    return {f"{name}_{j + 1}": float(x) for name, vector in values.items() for j, x in enumerate(vector)}


def timed(allocator: allocators.Allocator, case: Case) -> tuple[Allocation, float, float]:
    """``allocator.allocate`` on ``case``'s demand and weights, with the call's process CPU time and
    wall-clock time [s] (module docstring)."""
    demand, weights = np.asarray(case.demand), np.asarray(case.weights)
    wall, cpu = time.perf_counter_ns(), time.process_time_ns()
    allocation = allocator.allocate(demand, weights)
    cpu, wall = time.process_time_ns() - cpu, time.perf_counter_ns() - wall
    return allocation, 1e-9 * cpu, 1e-9 * wall


def run_chunk(chunk: Chunk) -> pd.DataFrame:
    """Build the allocator once, then allocate every case; failures become rows, never exceptions.

    With ``warmup`` one untimed call precedes the timed ones, so the timings are the steady-state cost
    (caches such as linf's per-fault plan are then warm, as in a running controller).
    """
    try:
        bounds = {} if chunk.layout.bounds is None else {"bounds": chunk.layout.bounds}
        allocator = allocators.create(
            chunk.allocator, chunk.layout.effectiveness, **bounds, **dict(chunk.options)
        )
    except Exception as exc:  # an allocator that cannot be built fails its chunk, not the sweep
        return conform(pd.DataFrame([failure(chunk.allocator, case, exc) for case in chunk.cases]))
    if chunk.warmup and chunk.cases:
        with contextlib.suppress(Exception):  # the timed call below records the same failure
            allocator.allocate(np.asarray(chunk.cases[0].demand), np.asarray(chunk.cases[0].weights))
    rows = []
    for case in chunk.cases:
        try:
            rows.append(measure(case, *timed(allocator, case)))
        except Exception as exc:
            rows.append(failure(chunk.allocator, case, exc))
    return conform(pd.DataFrame(rows))


def conform(frame: pd.DataFrame) -> pd.DataFrame:
    """The canonical column order and dtypes, identical for fresh rows and rows read back from CSV."""
    frame = frame.copy()
    frame[["rescue", "status", "error"]] = frame[["rescue", "status", "error"]].fillna("").astype(str)
    frame[["attainable", "feasible"]] = frame[["attainable", "feasible"]].astype(bool)
    vectors = sorted(
        (column for column in frame.columns if column not in COLUMNS),
        key=lambda column: (VECTORS.index(column.rsplit("_", 1)[0]), int(column.rsplit("_", 1)[1])),
    )
    return frame[[*COLUMNS, *vectors]]


def chunks_for(
    cases: CaseSet,
    allocator_names: Sequence[str],
    options: Mapping[str, Mapping[str, Any]] | None = None,
    warmup: bool = True,
) -> list[Chunk]:
    """Every (allocator, layout, fault) chunk, allocators outermost."""
    options = options or {}
    return [
        Chunk(name, cases.layout(layout), fault, group, tuple(sorted(options.get(name, {}).items())), warmup)
        for name in allocator_names
        for (layout, fault), group in cases.groups().items()
    ]


def run(
    cases: CaseSet,
    allocator_names: Sequence[str] | None = None,
    *,
    options: Mapping[str, Mapping[str, Any]] | None = None,
    jobs: int | None = None,
    scheduler: str | None = None,
    results_dir: str | os.PathLike[str] | None = None,
    resume: bool = False,
    progress: bool = True,
    warmup: bool = True,
) -> Sweep:
    """Run ``allocator_names`` (default: every registered one) over ``cases``.

    ``jobs`` worker processes (default: all cores; 1 runs in this process) or, with ``scheduler`` a Dask
    distributed address such as ``"tcp://host:8786"``, that cluster's workers (which must be able to
    import this package). ``options`` maps an allocator name to the options it is created with.
    """
    names = list(dict.fromkeys(allocators.names() if allocator_names is None else allocator_names))
    chunks = chunks_for(cases, names, options, warmup)
    if resume and results_dir is None:
        raise ValueError("resume=True needs a results_dir to resume from")
    folder = None if results_dir is None else Path(results_dir) / "chunks"
    frames: dict[str, pd.DataFrame] = {}
    rejected: list[str] = []
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
        done = [chunk for chunk in chunks if resume and (folder / f"{chunk.key}.csv").exists()]
        for chunk in done:
            try:
                frames[chunk.key] = read_chunk(folder / f"{chunk.key}.csv", chunk)
            except CorruptResultError as exc:
                rejected.append(str(folder / f"{chunk.key}.csv"))
                warnings.warn(f"{exc}; recomputing it", ResumeWarning, stacklevel=2)
    reused = tuple(frames)
    todo = [chunk for chunk in chunks if chunk.key not in frames]
    with tqdm(total=sum(len(c.cases) for c in chunks), unit="case", disable=not progress) as bar:
        bar.update(sum(len(frames[key]) for key in reused))
        for chunk, frame in completed(run_chunk, todo, jobs, scheduler):
            if folder is not None:
                atomic.write_csv(frame, folder / f"{chunk.key}.csv", checksum=True)
            frames[chunk.key] = frame
            bar.update(len(chunk.cases))
    ordered = [frames[chunk.key] for chunk in chunks] or [pd.DataFrame(columns=list(COLUMNS))]
    return Sweep(
        results=conform(pd.concat(ordered, ignore_index=True)),
        computed=tuple(chunk.key for chunk in todo),
        reused=reused,
        rejected=tuple(rejected),
    )


def read_chunk(path: Path, chunk: Chunk | None = None) -> pd.DataFrame:
    """A chunk written by :func:`run`, with the dtypes of a fresh one, checked against ``chunk``.

    Raises
    ------
    CorruptResultError
        Naming ``path``, if it does not match the checksum written beside it
        (:func:`benchmarks.atomic.read_verified`), does not parse, lacks a result column, or (with
        ``chunk``) does not hold exactly the chunk's cases in order with one value per vector entry.
    """
    try:
        text = atomic.read_verified(path)
        frame = pd.read_csv(io.StringIO(text), dtype={"rescue": str, "status": str, "error": str})
        rows = conform(frame)
    except atomic.ChecksumError as exc:
        raise CorruptResultError(str(exc)) from exc
    except (ValueError, KeyError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise CorruptResultError(
            f"{path} is not a readable result chunk ({type(exc).__name__}: {exc})"
        ) from exc
    if chunk is not None:
        expected = [case.id for case in chunk.cases]
        if rows["case_id"].tolist() != expected:
            raise CorruptResultError(
                f"{path} holds {len(rows)} rows, not the chunk's {len(expected)} cases in order "
                "(truncated or from another case set)"
            )
        k, m = len(chunk.cases[0].demand), len(chunk.cases[0].weights)
        vectors = [
            f"{name}_{j + 1}" for name, size in zip(VECTORS, (k, m, m, k), strict=True) for j in range(size)
        ]
        if sorted(rows.columns[len(COLUMNS) :]) != sorted(vectors):
            raise CorruptResultError(f"{path} lacks vector columns of its layout")
        ran = rows["error"] == ""
        defined = [name for name in MEASUREMENTS if name != "direction_error_deg"]  # NaN for tau = 0
        measured = rows.loc[ran, [*defined, *vectors]]
        if measured.isna().to_numpy().any() or (rows.loc[ran, "rescue"] == "").any():
            raise CorruptResultError(f"{path} has rows with missing values (a cut line)")
    return rows


Item = TypeVar("Item")
Result = TypeVar("Result")


def completed(
    function: Callable[[Item], Result], items: Sequence[Item], jobs: int | None, scheduler: str | None
) -> Iterator[tuple[Item, Result]]:
    """(item, function(item)) as each finishes: on the Dask cluster at ``scheduler``, a process pool of
    ``jobs`` workers (:func:`benchmarks.workers.pool`), or in this process; the benchmark's chunks and the
    campaign's runs both go through here."""
    if scheduler is not None:
        require_dask()
        from distributed import Client
        from distributed import as_completed as dask_completed

        with Client(scheduler) as client:
            futures = client.map(function, items, pure=False)
            item_of = {future.key: item for future, item in zip(futures, items, strict=True)}
            for future in dask_completed(futures):
                yield item_of[future.key], future.result()
        return
    workers = min(worker_count(jobs), len(items))
    if workers <= 1:
        for item in items:
            yield item, function(item)
        return
    executor = pool(workers)
    try:
        futures = {executor.submit(function, item): item for item in items}
        for future in as_completed(futures):
            yield futures[future], future.result()
    finally:  # on an interrupt, drop the items not started yet instead of finishing them all
        executor.shutdown(cancel_futures=True)


#: What to install for ``scheduler=``.
DASK_HINT = "a Dask scheduler needs the optional 'dask' extra: pip install 'auv-allocation[dask]'"


def require_dask() -> None:
    """Raise :class:`ImportError` with the install hint if Dask's ``distributed`` is missing."""
    try:
        import distributed  # noqa: F401
    except ImportError as exc:
        raise SolverUnavailableError(DASK_HINT) from exc
