"""Closed-loop campaigns: Sec. 5's claims as distributions over conditions, seeds, thrust limits, allocators.

A campaign is a grid of :class:`CampaignRun` s, conditions (``closedloop.conditions`` presets) x seeds
x T_m (``OdinParameters.max_thrust``, the thrust scale of Eq. 11) x allocators x fault knowledge
(``"true"``, ``"estimated"``; and per (conditions, seed, T_m) one run without fault accommodation,
``"none"``, through :data:`BLIND_ALLOCATOR`, the paper's baseline). The ideal conditions are
deterministic, so they get one seed (but a seeded allocator, ``hybrid``, keeps its seeds: its QPSO draws
random numbers); every other preset gets ``seeds`` seeds (sensor noise, current).

Each run is :func:`closedloop.simulate` on Odin's ``scenario`` and is reduced, in its worker, to one
JSON file ``runs/<key>.json`` (its SHA-256 beside it in ``<key>.json.sha256``) with its identity and
:func:`run_figures` (tracking metrics over the final :data:`WINDOW` seconds, detection delays and false
alarms): a campaign is resumable (valid files present are skipped; a corrupt, truncated, changed or
foreign one is named in a
:class:`~benchmarks.runner.ResumeWarning` and recomputed, :func:`read_record`) and its disk use stays
small. The runs go to a forkserver process pool sized by :func:`benchmarks.workers.worker_count`, whose
workers die with the campaign, or with ``scheduler`` to a Dask cluster; either way each record comes back
to this process, which writes it atomically (:mod:`benchmarks.atomic`). A tqdm bar on stderr counts
finished runs.

:func:`summarise` gives each metric's median and 5-95 % interval per grid cell, :func:`ratios` the
no-FA / FA RMS ratio per (conditions, seed, T_m, allocator, knowledge) and :func:`summarise_ratios`
its median and interval over seeds. With n seeds the 5 and 95 % quantiles are linear interpolations
between order statistics; for n <= 10 they are close to the minimum and maximum.

Run time of :func:`default_grid` (circle, 30 s at dt = 0.01 s, T_m in 8 values, ideal and lab-tank,
5 seeds; 144 runs): 82 s measured on 2 idle cores (`auv-alloc campaign`), 255 s while other jobs shared them.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import warnings
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from tqdm import tqdm

from allocators import registry
from allocators.excitation import Excitation, MultiSine
from benchmarks import atomic
from benchmarks.runner import CorruptResultError, ResumeWarning, completed
from closedloop import conditions as presets
from closedloop import metrics, scenarios, simulate
from closedloop.fault_knowledge import detection_thresholds
from closedloop.metrics import peak_utilisation
from closedloop.schema import Columns
from plant.parameters import OdinParameters

#: The final seconds over which RMS and max errors are taken (``closedloop.metrics``' default).
WINDOW = 20.0
#: The thrust limits T_m [N] of the default grid: from too weak to hold thruster 1's loss (40 N) to
#: strong enough to hide it (400 N); 80 N is the harness's default (``plant.parameters``).
THRUSTS: tuple[float, ...] = (40.0, 60.0, 70.0, 80.0, 100.0, 150.0, 200.0, 400.0)
#: The allocator of the runs without fault accommodation: the paper's pseudo-inverse on healthy weights.
BLIND_ALLOCATOR = "pinv"
#: The detector's thresholds on the loss 1 - w (``estimation.FaultEstimatorSettings``): a thruster counts
#: as faulty (for detection delays) when its true loss rises to the first (its weight falls to
#: :data:`FAULTY_WEIGHT` or below); a detection of a thruster whose true loss is below the second is a
#: false alarm.
DETECT_LOSS, CLEAR_LOSS = detection_thresholds()
FAULTY_WEIGHT = 1.0 - DETECT_LOSS
#: The null-space excitation of a run with ``excitation=True``, per vehicle: 0.3 of the range at most,
#: multi-sines of 0.1-0.7 Hz (:mod:`allocators.excitation`). A choice, tuned on seed 0 of Odin's circle and
#: of the Heavy's helix in the lab tank (issue 18's study, :mod:`benchmarks.estimation_study`, which
#: reports the other seeds).
EXCITATION: dict[str, Excitation] = {
    "odin": Excitation(amplitude=0.3, spectrum=MultiSine((0.3, 0.47, 0.71))),
    "bluerov2-heavy": Excitation(amplitude=0.3, spectrum=MultiSine((0.1, 0.17, 0.29, 0.41))),
}
#: Tracking error from this time on [s] for ``rms_error_after_5s`` (the start-up transient from an
#: offset start left out).
SETTLE = 5.0
#: The metrics every run file carries (``closedloop.metrics`` keys first).
METRICS: tuple[str, ...] = (
    "rms_position_error",
    "max_position_error",
    "rms_heading_error",
    "time_to_band",
    "peak_thrust",
    "unapplied_fraction",
    "max_error_5_to_10s",
    "max_error_after_10s",
    "rms_error_after_10s",
    "detection_delay",
    "missed_faults",
    "false_alarms",
    "weight_error",
    "weight_error_first_phase",
    "weight_error_settled",
    "weight_error_end",
    "rms_error_after_5s",
    "peak_utilisation",
    "excitation_level",
    "max_roll_error",
    "max_pitch_error",
    "at_bound_fraction",
    "wall_time",
)
#: The BlueROV2 Heavy's grid (issue 14): its four faulted scenarios x the three presets x every fault
#: knowledge x four allocators; ``pinv`` is the pseudo-inverse told whatever the knowledge says.
HEAVY_SCENARIOS: tuple[str, ...] = ("helix", "helix-fast", "lawnmower", "station-keeping")
HEAVY_CONDITIONS: tuple[str, ...] = ("ideal", "lab-tank", "harbour")
HEAVY_KNOWLEDGE: tuple[str, ...] = ("true", "estimated", "none")
HEAVY_ALLOCATORS: tuple[str, ...] = ("linf", "qp", "hybrid", "pinv")
#: What :func:`heavy_summary` reports per cell, with the factor to the unit it is shown in.
HEAVY_METRICS: dict[str, tuple[str, float]] = {
    "rms_position_error": ("RMS position [cm]", 100.0),
    "max_position_error": ("max position [cm]", 100.0),
    "rms_error_after_10s": ("RMS position t > 10 s [cm]", 100.0),
    "max_error_after_10s": ("max position t > 10 s [cm]", 100.0),
    "max_roll_error": ("max roll [deg]", 180.0 / math.pi),
    "max_pitch_error": ("max pitch [deg]", 180.0 / math.pi),
    "peak_thrust": ("peak abs(T)", 1.0),
    "at_bound_fraction": ("at a bound [% steps]", 100.0),
}


@dataclass(frozen=True)
class CampaignRun:
    """One closed-loop run of a campaign."""

    scenario: str
    conditions: str
    seed: int
    max_thrust: float | None  # T_m [N] of Odin's Eq. 11; None: the vehicle's own thrusters
    allocator: str
    fault_knowledge: str
    dt: float = 0.01
    duration: float | None = None
    #: The vehicle's :data:`EXCITATION` added to every allocation (issue 18), or none.
    excitation: bool = False

    @property
    def key(self) -> str:
        """A file-safe name that changes with any field (a field added later, at its default, leaves the
        names of the runs stored before it unchanged: :data:`LATER_FIELDS`)."""
        identity = {k: v for k, v in asdict(self).items() if LATER_FIELDS.get(k, _NONE) != v}
        digest = hashlib.sha1(repr(identity).encode()).hexdigest()[:10]
        thrust = "own" if self.max_thrust is None else f"{self.max_thrust:g}"
        return (
            f"{self.scenario}--{self.conditions}--{self.fault_knowledge}--{self.allocator}"
            f"--T{thrust}--s{self.seed}--{digest}"
        )


_NONE = object()
#: Fields added to :class:`CampaignRun` after campaigns were first stored, with their defaults: a record
#: without one is the record of a run with the default (so stored campaigns resume).
LATER_FIELDS: dict[str, object] = {"excitation": False}


def grid(
    scenario: str = "circle",
    conditions: Sequence[str] = ("ideal", "lab-tank"),
    seeds: int = 5,
    thrusts: Sequence[float] = THRUSTS,
    allocators: Sequence[str] = ("linf",),
    knowledge: Sequence[str] = ("true", "estimated"),
    *,
    dt: float = 0.01,
    duration: float | None = None,
) -> list[CampaignRun]:
    """The runs of a campaign (module docstring): one ``"none"`` run per cell beside the accommodated ones.

    Under an ideal preset (no noise, no current) a seed drives only a seeded allocator's own random numbers
    (``hybrid``'s QPSO): those keep every seed there, the others run seed 0 alone (as :func:`heavy_grid`).
    """
    scenarios.get(scenario)
    for name in conditions:
        presets.get(name)
    if seeds < 1:
        raise ValueError(f"seeds must be at least 1, got {seeds}")
    if "none" in knowledge:
        raise ValueError(f"'none' runs are added by the grid, through {BLIND_ALLOCATOR}; leave it out")
    runs = []
    for name in conditions:
        ideal = presets.get(name).ideal
        for seed in range(seeds):
            for thrust in thrusts:
                cell = (scenario, name, seed, float(thrust))
                if seed == 0 or not ideal:
                    runs.append(CampaignRun(*cell, BLIND_ALLOCATOR, "none", dt, duration))
                runs += [
                    CampaignRun(*cell, allocator, known, dt, duration)
                    for allocator in allocators
                    for known in knowledge
                    if seed == 0 or not ideal or _seeded(allocator)
                ]
    return runs


def heavy_grid(
    scenarios_: Sequence[str] = HEAVY_SCENARIOS,
    conditions: Sequence[str] = HEAVY_CONDITIONS,
    knowledge: Sequence[str] = HEAVY_KNOWLEDGE,
    allocators: Sequence[str] = HEAVY_ALLOCATORS,
    seeds: int = 5,
    *,
    dt: float = 0.01,
    duration: float | None = None,
) -> list[CampaignRun]:
    """The BlueROV2 Heavy's campaign: every (scenario, conditions, knowledge, allocator) x ``seeds`` seeds.

    The vehicle's own T200 thrusters (``max_thrust`` None). The ideal preset has no noise and no current,
    so a run's seed drives only the QPSO of the seeded allocators (``hybrid``): under ``ideal`` the others
    run one seed (seed 0), as :func:`grid` does for Odin (the helix's ideal cells, 5 seeds each with every
    allocator, gave identical metrics for every seed). The default is 4 scenarios x (ideal: 3 knowledge x
    (3 allocators x 1 + hybrid x 5 seeds); lab-tank and harbour: 2 x 3 x 4 x 5 seeds) = 576 runs of 40 to
    80 s.
    """
    for name in scenarios_:
        if scenarios.get(name).vehicle != "bluerov2-heavy":
            raise ValueError(f"scenario {name!r} is not the BlueROV2 Heavy's; choose from {HEAVY_SCENARIOS}")
    for name in conditions:
        presets.get(name)
    if seeds < 1:
        raise ValueError(f"seeds must be at least 1, got {seeds}")
    return [
        CampaignRun(scenario, name, seed, None, allocator, known, dt, duration)
        for scenario in scenarios_
        for name in conditions
        for known in knowledge
        for allocator in allocators
        for seed in range(seeds if _seeded(allocator) or not presets.get(name).ideal else 1)
    ]


def _seeded(allocator: str) -> bool:
    """Whether ``allocator`` draws random numbers (its runs differ by seed even under ideal conditions)."""
    return bool(registry.allocator_class(allocator).seeded)


def heavy_quick_grid() -> list[CampaignRun]:
    """A smoke test of :func:`heavy_grid`: 5 s helices, every preset, knowledge and allocator, 1 seed (36)."""
    return heavy_grid(("helix",), seeds=1, duration=5.0)


def default_grid() -> list[CampaignRun]:
    """``auv-alloc campaign``'s grid: :func:`grid` with its defaults (144 runs)."""
    return grid()


def quick_grid() -> list[CampaignRun]:
    """A smoke test: 6 s circles at T_m = 80 and 200 N, ideal and lab-tank, 2 seeds (18 runs)."""
    return grid(seeds=2, thrusts=(80.0, 200.0), duration=6.0)


def _fault_onsets(true_weights: np.ndarray, times: np.ndarray) -> list[tuple[int, float]]:
    """(thruster index, time) at which each thruster's true weight falls to FAULTY_WEIGHT or below (at
    t = 0 too), in time order."""
    faulty = true_weights <= FAULTY_WEIGHT
    before = np.vstack([np.zeros((1, faulty.shape[1]), dtype=bool), faulty[:-1]])
    rows, thrusters = np.nonzero(faulty & ~before)
    return [(int(i), float(times[k])) for k, i in zip(rows, thrusters, strict=True)]


def onset_delays(run: pd.DataFrame) -> list[dict[str, Any]]:
    """Per true fault onset (:func:`_fault_onsets`), in time order: ``thruster`` (1-based), ``onset`` [s]
    and ``delay`` [s] to the first detection of that thruster while the fault lasts, ``None`` if it was
    never detected then (missed). Empty for a run without estimated weights."""
    if "w_hat_1" not in run.columns:
        return []
    true = run[list(Columns.of(run).per_thruster("weight"))].to_numpy()
    return _onset_delays(run["t"].to_numpy(), true, run.attrs.get("detections", []))


def _onset_delays(t: np.ndarray, true: np.ndarray, detections: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """:func:`onset_delays` from the times, the true weights (N, m) and the detections."""
    found = []
    for thruster, onset in _fault_onsets(true, t):
        lasting = t[(t >= onset) & (true[:, thruster] <= FAULTY_WEIGHT)]
        end = float(lasting[-1]) if lasting.size else onset
        hits = [d["time"] for d in detections if d["thruster"] == thruster + 1 and onset <= d["time"] <= end]
        found.append({"thruster": thruster + 1, "onset": onset, "delay": min(hits) - onset if hits else None})
    return found


def _weight_error_at(t: np.ndarray, error: np.ndarray, time: float) -> float:
    """max_i |w_hat_i - w_i| at the first step at or after ``time`` (NaN after the run's end)."""
    if not time <= t[-1] + 1e-9:
        return math.nan
    return float(error[min(int(np.searchsorted(t, time - 1e-9)), t.size - 1)])


def estimation_figures(run: pd.DataFrame, window: float = WINDOW) -> dict[str, float]:
    """The fault estimator's numbers of a run with estimated weights (issue 18), NaN without them.

    ``weight_error_first_phase``: max_i |w_hat_i - w_i| at the last step before the true weights first
    change (the end of the first fault phase); ``weight_error_settled``: the same 10 s after their last
    change; ``weight_error_end``: at the last step; ``false_alarms``: detections of a thruster whose true
    loss was below :data:`CLEAR_LOSS` then; ``detection_delay`` and ``missed_faults``: the mean delay
    over the detected onsets of :func:`onset_delays` and how many were missed; ``weight_error``: the
    mean over the final ``window`` s of max_i |w_hat_i - w_i|.
    """
    numbers = dict.fromkeys(
        ("weight_error", "weight_error_first_phase", "weight_error_settled", "weight_error_end"), math.nan
    )
    numbers.update(detection_delay=math.nan, missed_faults=math.nan, false_alarms=math.nan)
    if "w_hat_1" not in run.columns:
        return numbers
    schema = Columns.of(run)
    t = run["t"].to_numpy()
    true = run[list(schema.per_thruster("weight"))].to_numpy()
    error = np.max(np.abs(run[list(schema.per_thruster("w_hat"))].to_numpy() - true), axis=1)
    changes = np.flatnonzero(np.any(np.diff(true, axis=0) != 0.0, axis=1))
    if changes.size:
        numbers["weight_error_first_phase"] = float(error[changes[0]])
    last_change = float(t[changes[-1] + 1]) if changes.size else 0.0
    numbers["weight_error_settled"] = _weight_error_at(t, error, last_change + 10.0)
    numbers["weight_error_end"] = float(error[-1])
    inside = t >= t[-1] + float(run.attrs["dt"]) - window - 1e-9
    numbers["weight_error"] = float(np.mean(error[inside]))
    detections = run.attrs.get("detections", [])
    delays = [onset["delay"] for onset in _onset_delays(t, true, detections)]
    index = np.clip(np.searchsorted(t, [d["time"] for d in detections]), 0, t.size - 1)
    false = sum(
        1 for d, k in zip(detections, index, strict=True) if 1.0 - true[k, d["thruster"] - 1] < CLEAR_LOSS
    )
    found = [d for d in delays if d is not None]
    numbers.update(
        detection_delay=float(np.mean(found)) if found else math.nan,
        missed_faults=float(len(delays) - len(found)),
        false_alarms=float(false),
    )
    return numbers


def run_figures(run: pd.DataFrame, window: float = WINDOW) -> dict[str, float]:
    """The campaign's numbers for one run (NaN where they do not apply).

    Tracking: ``rms_position_error``, ``max_position_error``, ``rms_heading_error``, ``time_to_band``,
    ``peak_thrust``, ``unapplied_fraction`` (:func:`closedloop.metrics` over the final ``window`` s);
    ``max_error_5_to_10s`` and ``max_error_after_10s``, max e_pos [m] over 5 s <= t <= 10 s and t > 10 s
    (Sec. 5.1's "perfect tracking after the first 5 s" and its fault change at 10 s), and
    ``rms_error_after_10s``, the RMS of e_pos over t > 10 s: on a 60 s run the final window starts at
    40 s, long after the faults' first transients, which is where a blind allocator pays.
    ``rms_error_after_5s``, the same over t >= :data:`SETTLE`; ``peak_utilisation``, the largest
    thrust over its bound (T / upper or T / lower, every thruster and step); ``excitation_level``, the mean
    share of the null-space excitation applied (0 without).
    Faults, runs with estimated weights only: :func:`estimation_figures` (``weight_error`` over the same
    final ``window``).
    """
    found = metrics(run, window=window)
    numbers = {key: found[key] for key in METRICS if key in found}
    t, error = run["t"].to_numpy(), run["e_pos"].to_numpy()
    between, after = (t >= 5.0) & (t <= 10.0), t > 10.0
    numbers["max_error_5_to_10s"] = float(error[between].max()) if between.any() else math.nan
    numbers["max_error_after_10s"] = float(error[after].max()) if after.any() else math.nan
    numbers["rms_error_after_10s"] = float(np.sqrt(np.mean(error[after] ** 2))) if after.any() else math.nan
    settled = t >= SETTLE
    numbers["rms_error_after_5s"] = (
        float(np.sqrt(np.mean(error[settled] ** 2))) if settled.any() else math.nan
    )
    thrust = run[list(Columns.of(run).per_thruster("thrust"))].to_numpy()
    numbers["peak_utilisation"] = peak_utilisation(run, thrust)
    numbers["excitation_level"] = float(run["excitation"].mean()) if "excitation" in run.columns else 0.0
    numbers.update(estimation_figures(run, window))
    return numbers


def execute(run: CampaignRun) -> dict[str, Any]:
    """Simulate ``run`` and return its record: the run's fields, :func:`run_figures`, the detections."""
    start = time.perf_counter()
    parameters = None if run.max_thrust is None else OdinParameters(max_thrust=run.max_thrust)
    frame = simulate(
        run.scenario,
        allocator=run.allocator,
        dt=run.dt,
        parameters=parameters,
        duration=run.duration,
        seed=run.seed,
        conditions=run.conditions,
        fault_knowledge=run.fault_knowledge,
        excitation=EXCITATION[scenarios.get(run.scenario).vehicle] if run.excitation else None,
    )
    figures = run_figures(frame)
    figures["wall_time"] = time.perf_counter() - start
    duration = len(frame) * run.dt
    return {
        **asdict(run),
        "window": min(WINDOW, duration),
        "run_duration": duration,
        **figures,
        "detections": frame.attrs.get("detections", []),
        "onsets": onset_delays(frame),
    }


def read_record(path: Path, run: CampaignRun) -> dict[str, Any]:
    """The record of ``run`` in ``path``, checked: it still has the checksum written beside it, parses,
    and its identity fields are ``run``'s.

    Raises
    ------
    CorruptResultError
        Naming ``path`` and what is wrong (changed since written, truncated JSON, not a record, another
        run's record).
    """
    try:
        record = json.loads(atomic.read_verified(path))
    except atomic.ChecksumError as exc:
        raise CorruptResultError(str(exc)) from exc
    except ValueError as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        raise CorruptResultError(f"{path} is not a readable run record ({exc})") from exc
    if not isinstance(record, dict):
        raise CorruptResultError(f"{path} is not a run record (a JSON {type(record).__name__})")
    identity = asdict(run)
    if any(record.get(key, LATER_FIELDS.get(key, _NONE)) != value for key, value in identity.items()):
        raise CorruptResultError(f"{path} does not hold the record of run {run.key}")
    return record


def _valid_records(todo: list[CampaignRun], folder: Path) -> dict[CampaignRun, dict[str, Any]]:
    """The runs whose files are present and valid; invalid ones are named in a warning (then redone)."""
    found: dict[CampaignRun, dict[str, Any]] = {}
    for run in todo:
        path = folder / f"{run.key}.json"
        if not path.exists():
            continue
        try:
            found[run] = read_record(path, run)
        except CorruptResultError as exc:
            warnings.warn(f"{exc}; recomputing it", ResumeWarning, stacklevel=3)
    return found


@dataclass(frozen=True)
class Campaign:
    """A finished campaign: one row per run, and which runs were computed now or read back."""

    results: pd.DataFrame
    computed: int
    reused: int
    seconds: float


def run_campaign(
    runs: Iterable[CampaignRun],
    directory: str | Path,
    *,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = False,
) -> Campaign:
    """Every run without a valid file in ``directory/runs`` (then all rows, in the order of ``runs``).

    ``jobs`` worker processes (default: all cores; 1 runs in this process) or, with ``scheduler`` a Dask
    distributed address such as ``"tcp://host:8786"``, that cluster's workers (which must be able to
    import this package); the results are the same either way.
    """
    start = time.perf_counter()
    folder = Path(directory) / "runs"
    folder.mkdir(parents=True, exist_ok=True)
    todo = list(dict.fromkeys(runs))
    records = _valid_records(todo, folder)
    missing = [run for run in todo if run not in records]
    with tqdm(total=len(missing), desc="campaign runs", unit="run", disable=not progress) as bar:
        for run, record in completed(execute, missing, jobs, scheduler):
            text = json.dumps(record, indent=1, default=float)
            atomic.write_text(folder / f"{run.key}.json", text, checksum=True)
            records[run] = json.loads(text)  # as a resumed campaign reads it back
            bar.update()
    frame = pd.DataFrame([records[run] for run in todo])
    return Campaign(frame, len(missing), len(todo) - len(missing), time.perf_counter() - start)


CELL: tuple[str, ...] = ("scenario", "conditions", "max_thrust", "allocator", "fault_knowledge")


def _quantiles(values: pd.Series) -> dict[str, float]:
    finite = values.dropna().to_numpy(dtype=float)
    if finite.size == 0:
        return {"median": math.nan, "p5": math.nan, "p95": math.nan, "n": 0.0}
    low, mid, high = np.quantile(finite, [0.05, 0.5, 0.95])
    return {"median": float(mid), "p5": float(low), "p95": float(high), "n": float(finite.size)}


def summarise(results: pd.DataFrame, keys: Sequence[str] = METRICS) -> pd.DataFrame:
    """Per grid cell (:data:`CELL`) and metric: median, 5 % and 95 % quantiles over seeds, and n."""
    rows = []
    for cell, group in results.groupby(list(CELL), sort=True):
        for key in (key for key in keys if key in group):
            rows.append({**dict(zip(CELL, cell, strict=True)), "metric": key, **_quantiles(group[key])})
    return pd.DataFrame(rows)


HEAVY_CELL: tuple[str, ...] = ("scenario", "conditions", "fault_knowledge", "allocator")


def heavy_summary(results: pd.DataFrame) -> pd.DataFrame:
    """Per Heavy cell (:data:`HEAVY_CELL`): median, 5 % and 95 % quantiles over seeds of each
    :data:`HEAVY_METRICS` key (in its unit), and n; errors over the final ``window`` s of each run."""
    rows = []
    for cell, group in results.groupby(list(HEAVY_CELL), sort=False):
        row: dict[str, Any] = dict(zip(HEAVY_CELL, cell, strict=True))
        row["window_s"] = float(group["window"].iloc[0])
        for key, (title, factor) in HEAVY_METRICS.items():
            found = _quantiles(factor * group[key]) if key in group else _quantiles(pd.Series(dtype=float))
            row.update({f"{title} median": found["median"], f"{title} p5": found["p5"]})
            row.update({f"{title} p95": found["p95"]})
            row["n"] = found["n"]
        rows.append(row)
    return pd.DataFrame(rows)


def heavy_markdown(results: pd.DataFrame) -> str:
    """summary.md of a Heavy campaign: each metric as median [5 %, 95 %] over seeds, per cell."""
    from benchmarks.markdown import markdown_table

    table = heavy_summary(results)
    shown = table[[*HEAVY_CELL, "n"]].copy()
    for title, _ in HEAVY_METRICS.values():
        shown[title] = [
            f"{m:.3g} [{lo:.3g}, {hi:.3g}]"
            for m, lo, hi in zip(
                table[f"{title} median"], table[f"{title} p5"], table[f"{title} p95"], strict=True
            )
        ]
    duration = results["run_duration"].max()
    return "\n".join(
        [
            "# Campaign: BlueROV2 Heavy",
            "",
            f"{len(results)} runs; vehicle bluerov2-heavy (T200 thrusters), RK4 at dt = "
            f"{results['dt'].iloc[0]:g} s, cascaded controller, runs of up to {duration:g} s, errors over "
            f"the final {results['window'].max():g} s; median [5 %, 95 %] over the seeds of each cell (n).",
            "",
            markdown_table(shown),
            "",
        ]
    )


def is_heavy(results: pd.DataFrame) -> bool:
    """Whether a campaign's rows are the Heavy's (its own thrusters: no T_m)."""
    return bool(results["max_thrust"].isna().all())


def ratios(results: pd.DataFrame) -> pd.DataFrame:
    """rms(no FA) / rms(knowledge) per (conditions, seed, T_m, allocator, knowledge in true / estimated)."""
    blind = results[results["fault_knowledge"] == "none"].set_index(
        ["scenario", "conditions", "seed", "max_thrust"]
    )["rms_position_error"]
    accommodated = results[results["fault_knowledge"] != "none"]
    rows = []
    for _, row in accommodated.iterrows():
        reference = blind.get((row["scenario"], row["conditions"], row["seed"], row["max_thrust"]))
        rows.append(
            {
                **{key: row[key] for key in ("scenario", "conditions", "seed", "max_thrust")},
                **{key: row[key] for key in ("allocator", "fault_knowledge", "dt", "window")},
                "ratio": float(reference) / row["rms_position_error"] if reference is not None else math.nan,
            }
        )
    return pd.DataFrame(rows)


def summarise_ratios(table: pd.DataFrame) -> pd.DataFrame:
    """:func:`ratios` per (conditions, T_m, allocator, knowledge): median and 5-95 % interval over seeds."""
    keys = ["scenario", "conditions", "max_thrust", "allocator", "fault_knowledge", "dt", "window"]
    rows = [
        {**dict(zip(keys, cell, strict=True)), **_quantiles(group["ratio"])}
        for cell, group in table.groupby(keys, sort=True)
    ]
    return pd.DataFrame(rows)


def holds(table: pd.DataFrame, threshold: float = 5.0) -> pd.DataFrame:
    """Per (conditions, allocator, knowledge): the T_m at which the ratio's 5 % quantile is >= ``threshold``.

    ``thrusts`` lists them; ``lowest`` / ``highest`` bound the contiguous range around the largest
    ratio (NaN if the claim holds nowhere).
    """
    rows = []
    for cell, group in table.groupby(["scenario", "conditions", "allocator", "fault_knowledge"], sort=True):
        ordered = group.sort_values("max_thrust")
        good = (ordered["p5"] >= threshold).to_numpy()
        thrusts = ordered["max_thrust"].to_numpy()
        lowest = highest = math.nan
        if good.any():
            peak = int(np.nanargmax(ordered["median"].to_numpy()))
            if good[peak]:
                low = high = peak
                while low > 0 and good[low - 1]:
                    low -= 1
                while high < good.size - 1 and good[high + 1]:
                    high += 1
                lowest, highest = float(thrusts[low]), float(thrusts[high])
        rows.append(
            {
                **dict(zip(("scenario", "conditions", "allocator", "fault_knowledge"), cell, strict=True)),
                "threshold": threshold,
                "lowest": lowest,
                "highest": highest,
                "thrusts": " ".join(f"{t:g}" for t in thrusts[good]),
            }
        )
    return pd.DataFrame(rows)


def campaign_markdown(results: pd.DataFrame, threshold: float = 5.0) -> str:
    """summary.md: the ratio per T_m (median [5 %, 95 %]), where >= ``threshold`` holds, and the grid
    (a Heavy campaign: :func:`heavy_markdown`)."""
    from benchmarks.markdown import markdown_table

    if is_heavy(results):
        return heavy_markdown(results)
    table = summarise_ratios(ratios(results))
    shown = table.assign(
        ratio=[
            f"{m:.3g} [{lo:.3g}, {hi:.3g}]"
            for m, lo, hi in zip(table["median"], table["p5"], table["p95"], strict=True)
        ]
    )[["conditions", "allocator", "fault_knowledge", "max_thrust", "n", "ratio", "dt", "window"]]
    faults = summarise(
        results[results["fault_knowledge"] == "estimated"], ("detection_delay", "false_alarms")
    )
    lines = [
        "# Campaign",
        "",
        f"{len(results)} runs of `{results['scenario'].iloc[0]}`; conditions "
        f"{', '.join(sorted(results['conditions'].unique()))}; T_m "
        f"{', '.join(f'{t:g}' for t in sorted(results['max_thrust'].unique()))} N.",
        "",
        "## No-FA / FA RMS position error (final window): median [5 %, 95 %] over seeds",
        "",
        markdown_table(shown),
        "",
        f"## Where the ratio's 5 % quantile is at least {threshold:g}x",
        "",
        markdown_table(holds(table, threshold)),
        "",
        "## Estimated faults: detection delay [s] and false alarms per run",
        "",
        markdown_table(faults) if len(faults) else "(no estimated runs)",
        "",
    ]
    return "\n".join(lines)


def write_campaign(campaign: Campaign, directory: str | Path, *, draw: bool = True) -> list[Path]:
    """results.csv, summary.csv, ratios.csv, ratio_summary.csv, summary.md and (``draw``) plots/*.png."""
    out = Path(directory)
    results = campaign.results
    if is_heavy(results):
        return [
            atomic.write_csv(results.drop(columns=["detections"]), out / "results.csv"),
            atomic.write_csv(heavy_summary(results), out / "summary.csv"),
            atomic.write_text(out / "summary.md", heavy_markdown(results)),
        ]
    table = ratios(results)
    tables = {
        "results.csv": results.drop(columns=["detections"]),
        "summary.csv": summarise(results),
        "ratios.csv": table,
        "ratio_summary.csv": summarise_ratios(table),
    }
    written = [atomic.write_csv(frame, out / name) for name, frame in tables.items()]
    written.append(atomic.write_text(out / "summary.md", campaign_markdown(results)))
    if draw:
        from benchmarks import campaign_plots

        written.append(
            campaign_plots.ratio_vs_thrust(tables["ratio_summary.csv"], out / "plots" / "ratio_vs_thrust.png")
        )
        written.append(campaign_plots.rms_by_allocator(results, out / "plots" / "rms_by_allocator.png"))
    return written
