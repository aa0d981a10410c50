"""Issue 18's estimation study: can the estimator tell the thrusters apart, with and without excitation?

``python -m benchmarks.estimation_study --seeds 0 1 2 --out results/estimation`` runs, per case and seed,
five closed loops under ``lab-tank`` (or ``--conditions``) with ``linf`` (or ``--allocator``):

=====================  ============================================================================
config                 what the allocator is told, and whether null-space excitation is on
=====================  ============================================================================
``estimated``          today's online estimate (``fault_knowledge="estimated"``), no excitation
``identified``         ``fault_knowledge="identified"`` (``closedloop.fault_knowledge``), no excitation
``identified+exc``     the same with :data:`EXCITATION` (``allocators.excitation``)
``true``               the true weights, no excitation (the tracking reference)
``true+exc``           the true weights with excitation: what the excitation itself costs
=====================  ============================================================================

Cases: Odin's circle and a steady straight run (:data:`STRAIGHT`, 0.3 m/s), the Heavy's helix and station
keeping, each with its scenario's faults. Per run (:func:`metrics`): the largest weight error
max_i |w_hat_i - w_i| at the end of the healthy / first phase (9.99 s), 10 s after the last change of the
true weights, and at the end; the detection delay of each fault onset (a true loss crossing the detector's
``detect_loss``, 0.3), per onset; false alarms (detections of a thruster whose true loss is below
``clear_loss``, 0.15); RMS position error after :data:`SETTLE`; peak utilisation; mean excitation level.
:func:`summary` gives median [min, max] over seeds; :func:`figure` the estimated weights against the
truth over time for one seed per vehicle. Durations are shortened (``--duration``, 30.5 s) to save CPU:
the Heavy's last fault change is at 20 s, so the run ends just after the 10 s mark the issue scores.
Each run is pickled into ``<out>/runs`` as it ends; a rerun with the same arguments reuses them.
"""

from __future__ import annotations

import argparse
import math
import pickle
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from allocators.excitation import Excitation, MultiSine
from benchmarks.markdown import cell_text
from closedloop.fault_knowledge import detection_thresholds
from closedloop.scenarios import Scenario
from closedloop.scenarios import get as scenario
from closedloop.simulate import simulate
from closedloop.trajectories import Sinusoid
from plant.faults import PAPER_FAULTS

#: Odin's steady straight run: x_d = 0.3 t along the x axis, heading 0 (the sinusoid with no amplitude),
#: from rest at the origin, Sec. 5's faults: a steady manoeuvre, thrust nearly constant.
STRAIGHT = Scenario(
    "straight",
    Sinusoid(speed=0.3, amplitude=0.0),
    initial=(0.0, 0.0, 0.0),
    duration=30.0,
    faults=PAPER_FAULTS,
    description="a steady straight run at 0.3 m/s with Sec. 5's faults",
)
CASES: tuple[tuple[str, str | Scenario], ...] = (
    ("odin", "circle"),
    ("odin", STRAIGHT),
    ("bluerov2-heavy", "helix"),
    ("bluerov2-heavy", "station-keeping"),
)
#: The excitation of the study per vehicle: 0.3 of the range at most, multi-sines of 0.1-0.7 Hz. A choice,
#: tuned on seed 0 of Odin's circle and of the Heavy's helix (lab tank); the study reports other seeds.
EXCITATION: dict[str, Excitation] = {
    "odin": Excitation(amplitude=0.3, spectrum=MultiSine((0.3, 0.47, 0.71))),
    "bluerov2-heavy": Excitation(amplitude=0.3, spectrum=MultiSine((0.1, 0.17, 0.29, 0.41))),
}
CONFIGS: tuple[tuple[str, str, bool], ...] = (
    ("estimated", "estimated", False),
    ("identified", "identified", False),
    ("identified+exc", "identified", True),
    ("true", "true", False),
    ("true+exc", "true", True),
)
#: RMS tracking error is taken from this time on [s] (the start-up transient from the offset start excluded).
SETTLE = 5.0
#: One run: (vehicle, scenario, config, fault knowledge, excited, seed, conditions, allocator, duration).
Job = tuple[str, str | Scenario, str, str, bool, int, str, str, float]
#: The detector's thresholds on the loss 1 - w: an onset crosses the first, a false alarm is below the second.
DETECT_LOSS, CLEAR_LOSS = detection_thresholds()


def _weights(frame: pd.DataFrame, kind: str) -> np.ndarray:
    m = frame.attrs["thrusters"]
    return frame[[f"{kind}_{i + 1}" for i in range(m)]].to_numpy()


def _error_at(frame: pd.DataFrame, time: float) -> float:
    if "w_hat_1" not in frame or time > frame.t.iloc[-1] + 1e-9:
        return math.nan
    row = int(np.searchsorted(frame.t.to_numpy(), time - 1e-9))
    row = min(row, len(frame) - 1)
    return float(np.max(np.abs(_weights(frame, "w_hat")[row] - _weights(frame, "weight")[row])))


def onsets(frame: pd.DataFrame) -> list[tuple[int, float]]:
    """(thruster 0-based, time) where a true loss first rises above ``detect_loss`` (from t = 0 too)."""
    loss = 1.0 - _weights(frame, "weight")
    faulty = loss > DETECT_LOSS
    times = frame.t.to_numpy()
    found = []
    for i in range(faulty.shape[1]):
        starts = np.flatnonzero(faulty[:, i] & ~np.r_[False, faulty[:-1, i]])
        found += [(i, float(times[k])) for k in starts]
    return sorted(found, key=lambda pair: pair[1])


def metrics(frame: pd.DataFrame) -> dict[str, Any]:
    """One run's numbers (module docstring)."""
    times = frame.t.to_numpy()
    true = _weights(frame, "weight")
    changes = times[1:][np.any(np.diff(true, axis=0) != 0.0, axis=1)]
    last_change = float(changes[-1]) if changes.size else 0.0
    detections = frame.attrs.get("detections", [])
    delays = {}
    for thruster, start in onsets(frame):
        later = [d["time"] for d in detections if d["thruster"] == thruster + 1 and d["time"] >= start]
        delays[f"delay_T{thruster + 1}@{start:g}s"] = (later[0] - start) if later else math.inf
    false = 0
    for d in detections:
        row = min(int(np.searchsorted(times, d["time"] - 1e-9)), len(times) - 1)
        false += int(1.0 - true[row, d["thruster"] - 1] < CLEAR_LOSS)
    lower, upper = (np.asarray(b) for b in frame.attrs["bounds"])
    thrust = _weights(frame, "thrust")
    used = np.where(thrust >= 0.0, thrust / upper, thrust / lower)
    settled = times >= SETTLE
    return {
        "error_first_phase": _error_at(frame, 9.99),
        "error_settled": _error_at(frame, last_change + 10.0),
        "error_end": _error_at(frame, float(times[-1])),
        **delays,
        "false_alarms": false if "w_hat_1" in frame else math.nan,
        "rms_position": float(np.sqrt(np.mean(frame.e_pos.to_numpy()[settled] ** 2))),
        "peak_utilisation": float(used.max()),
        "excitation": float(frame["excitation"].mean()) if "excitation" in frame else 0.0,
    }


def one_run(job: Job) -> dict[str, Any]:
    """A study run: (vehicle, scenario, config, knowledge, excited, seed, conditions, allocator, duration)."""
    vehicle, case, config, knowledge, excited, seed, conditions, allocator, duration = job
    frame = simulate(
        case,
        vehicle=vehicle,
        allocator=allocator,
        conditions=conditions,
        fault_knowledge=knowledge,
        seed=seed,
        duration=duration,
        excitation=EXCITATION[vehicle] if excited else None,
    )
    name = case if isinstance(case, str) else case.name
    row = {"vehicle": vehicle, "scenario": name, "config": config, "seed": seed, **metrics(frame)}
    weights = frame[["t", *[c for c in frame.columns.astype(str) if c.startswith(("w_hat_", "weight_"))]]]
    row["trace"] = weights.iloc[::10].reset_index(drop=True)
    return row


def jobs(
    seeds: Sequence[int],
    *,
    conditions: str = "lab-tank",
    allocator: str = "linf",
    duration: float | None = 30.5,
    cases: Sequence[tuple[str, str | Scenario]] = CASES,
    configs: Sequence[tuple[str, str, bool]] = CONFIGS,
) -> list[Job]:
    """Every (case, config, seed) run, seed by seed (so a cut-short study has whole seeds first)."""
    found: list[Job] = []
    for seed in seeds:
        for vehicle, case in cases:
            span = scenario(case).duration if duration is None else min(duration, scenario(case).duration)
            found += [
                (vehicle, case, c, knowledge, on, seed, conditions, allocator, span)
                for c, knowledge, on in configs
            ]
    return found


def study(
    todo: Sequence[Job], store: Path | None = None, workers: int = 1, *, stored_only: bool = False
) -> list[dict[str, Any]]:
    """Every job's metrics, with a 10-step subsample of its weights (``trace``); each row is also pickled
    into ``store`` as it finishes (a study cut short keeps what it ran, and a rerun skips it).
    ``stored_only``: summarise what ``store`` holds, run nothing."""
    rows, pending = [], []
    for job in todo:
        path = None if store is None else store / f"{_key(job)}.pkl"
        if path is not None and path.exists():
            rows.append(pickle.loads(path.read_bytes()))
        elif not stored_only:
            pending.append((job, path))

    def keep(row: dict[str, Any], path: Path | None) -> None:
        if path is not None:
            path.write_bytes(pickle.dumps(row))
        rows.append(row)

    if workers <= 1:
        for job, path in pending:
            keep(one_run(job), path)
        return rows
    with ProcessPoolExecutor(workers) as pool:
        for (_, path), row in zip(pending, pool.map(one_run, [job for job, _ in pending]), strict=True):
            keep(row, path)
    return rows


def _key(job: Job) -> str:
    vehicle, case, config, _, _, seed, conditions, allocator, span = job
    name = case if isinstance(case, str) else case.name
    return f"{vehicle}_{name}_{config}_{seed}_{conditions}_{allocator}_{span:g}s"


_ESTIMATING = ("estimated", "identified", "identified+exc")


def summary(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """Median [min, max] over seeds of every metric, per vehicle, scenario and config; seeds counted.

    A fault onset an estimating config never detected counts as an infinite delay (``inf``)."""
    frame = pd.DataFrame([{k: v for k, v in row.items() if k != "trace"} for row in rows])
    keys = ["vehicle", "scenario", "config"]
    values = [str(c) for c in frame.columns if c not in (*keys, "seed")]
    for column in (c for c in values if c.startswith("delay_")):  # an onset of this case, not detected
        applies = frame.groupby(["vehicle", "scenario"])[column].transform(lambda v: v.notna().any())
        frame.loc[applies & frame[column].isna() & frame.config.isin(_ESTIMATING), column] = math.inf
    out = []
    for key, group in frame.groupby(keys, sort=False):
        entry: dict[str, Any] = dict(zip(keys, key, strict=True)) | {"seeds": len(group)}
        for column in values:
            data = group[column].dropna()
            if data.empty:
                continue
            entry[column] = (
                f"{cell_text(data.median(), 3)} [{cell_text(data.min(), 3)}, {cell_text(data.max(), 3)}]"
            )
            if data.size < len(group):
                entry[column] += f" ({len(group) - data.size} missed)"
        out.append(entry)
    return pd.DataFrame(out)


def excitation_cost(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """Per case and seed: RMS position error with true weights, excitation on / off (the ratio's median)."""
    frame = pd.DataFrame([{k: v for k, v in row.items() if k != "trace"} for row in rows])
    true = frame[frame.config == "true"].set_index(["vehicle", "scenario", "seed"]).rms_position
    excited = frame[frame.config == "true+exc"].set_index(["vehicle", "scenario", "seed"]).rms_position
    ratio = (excited / true).dropna().rename("rms_ratio").reset_index()
    return (
        ratio.groupby(["vehicle", "scenario"]).rms_ratio.agg(["median", "min", "max", "count"]).reset_index()
    )


def figure(rows: list[dict[str, Any]], vehicle: str, scenario_name: str, seed: int, path: Path) -> Path:
    """Estimated weights against the truth over time, ``estimated`` and ``identified+exc``, one run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = {
        row["config"]: row["trace"]
        for row in rows
        if (row["vehicle"], row["scenario"], row["seed"]) == (vehicle, scenario_name, seed)
    }
    panels = [c for c in ("estimated", "identified", "identified+exc") if c in chosen]
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 3.6), sharey=True, squeeze=False)
    for axis, config in zip(axes[0], panels, strict=True):
        trace = chosen[config]
        m = sum(1 for c in trace if c.startswith("weight_"))
        for i in range(m):
            (line,) = axis.plot(trace.t, trace[f"w_hat_{i + 1}"], lw=1.2, label=f"w_hat_{i + 1}")
            axis.plot(trace.t, trace[f"weight_{i + 1}"], ls="--", lw=0.9, color=line.get_color())
        axis.set_title(f"{config}")
        axis.set_xlabel("t [s]")
        axis.set_ylim(-0.05, 1.1)
    axes[0][0].set_ylabel("weight (dashed: truth)")
    axes[0][-1].legend(fontsize=7, ncol=2, loc="lower left")
    fig.suptitle(f"{vehicle}, {scenario_name}, lab-tank, seed {seed}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--out", type=Path, default=Path("results/estimation"))
    parser.add_argument("--conditions", default="lab-tank")
    parser.add_argument("--allocator", default="linf")
    parser.add_argument("--duration", type=float, default=30.5)
    parser.add_argument("--configs", nargs="+", default=[c[0] for c in CONFIGS])
    parser.add_argument("--cases", nargs="+", default=None, help="scenario names among the study's")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--stored", action="store_true", help="summarise the stored runs only, run nothing")
    args = parser.parse_args(argv)
    cases = [
        c for c in CASES if args.cases is None or (c[1] if isinstance(c[1], str) else c[1].name) in args.cases
    ]
    configs = [c for c in CONFIGS if c[0] in args.configs]
    args.out.mkdir(parents=True, exist_ok=True)
    store = args.out / "runs"
    store.mkdir(exist_ok=True)
    todo = jobs(
        args.seeds,
        conditions=args.conditions,
        allocator=args.allocator,
        duration=args.duration,
        cases=cases,
        configs=configs,
    )
    rows = study(todo, store, args.workers, stored_only=args.stored)
    pd.DataFrame([{k: v for k, v in row.items() if k != "trace"} for row in rows]).to_csv(
        args.out / "runs.csv", index=False
    )
    table = summary(rows)
    table.to_csv(args.out / "summary.csv", index=False)
    cost = excitation_cost(rows)
    cost.to_csv(args.out / "excitation_cost.csv", index=False)
    with pd.option_context("display.width", 250, "display.max_columns", 40, "display.max_colwidth", 40):
        print(table.T.to_string())
        print(cost.to_string(index=False))
    for vehicle, case in cases:
        name = case if isinstance(case, str) else case.name
        if name in ("circle", "helix"):
            figure(rows, vehicle, name, args.seeds[0], args.out / f"weights_{vehicle}_{name}.png")


if __name__ == "__main__":
    main()
