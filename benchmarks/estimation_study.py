"""Issue 18's estimation study: can the estimator tell the thrusters apart, with and without excitation?

``python -m benchmarks.estimation_study --seeds 1 2 3 4 5 --out results/estimation`` runs, per case,
conditions (``--conditions``, default ``lab-tank``), allocator (``--allocator``, default ``linf``) and seed,
five closed loops:

=====================  ============================================================================
config                 what the allocator is told, and whether null-space excitation is on
=====================  ============================================================================
``estimated``          today's online estimate (``fault_knowledge="estimated"``), no excitation
``identified``         ``fault_knowledge="identified"`` (``closedloop.fault_knowledge``), no excitation
``identified+exc``     the same with the vehicle's :data:`EXCITATION` (``allocators.excitation``)
``true``               the true weights, no excitation (the tracking reference)
``true+exc``           the true weights with excitation: what the excitation itself costs
=====================  ============================================================================

Cases (:data:`CASES`): Odin's circle and its steady straight run (``straight``, 0.3 m/s), the Heavy's
helix, helix-fast and station keeping, each with its scenario's faults. The study is a campaign
(:mod:`benchmarks.campaign`, :func:`grid` gives its runs): each run is one checksummed JSON record in
``<out>/runs``, written atomically as it ends, so a study cut short (or killed) resumes where it stopped,
and a corrupt record is named and run again. Per run (:func:`benchmarks.campaign.run_figures`): the
largest weight error max_i |w_hat_i - w_i| at the end of the first fault phase, 10 s after the last
change of the true weights and at the end; the detection delay of each fault onset (a true loss crossing
the detector's ``detect_loss``, 0.3), per onset; false alarms (detections of a thruster whose true loss is
below ``clear_loss``, 0.15); RMS position error from :data:`benchmarks.campaign.SETTLE` s on; peak
utilisation; mean excitation level. :func:`summary` gives median [min, max] over seeds; :func:`figure` the
estimated weights against the truth over time for one run per vehicle. Durations are shortened
(``--duration``, 30.5 s) to save CPU: the Heavy's last fault change is at 20 s, so the run ends just after
the 10 s mark the issue scores.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from benchmarks import atomic
from benchmarks import campaign as campaigns
from benchmarks.campaign import EXCITATION, CampaignRun
from benchmarks.markdown import cell_text, markdown_table
from closedloop import scenarios
from closedloop.simulate import simulate

__all__ = ["CASES", "CONFIGS", "EXCITATION", "excitation_cost", "figure", "grid", "markdown", "summary"]

#: The study's scenarios: Odin's circle and steady straight run, the Heavy's helix, helix-fast and station
#: keeping (issue 18's list).
CASES: tuple[str, ...] = ("circle", "straight", "helix", "helix-fast", "station-keeping")
#: config -> (fault knowledge, excitation on).
CONFIGS: dict[str, tuple[str, bool]] = {
    "estimated": ("estimated", False),
    "identified": ("identified", False),
    "identified+exc": ("identified", True),
    "true": ("true", False),
    "true+exc": ("true", True),
}
#: The configs that estimate the weights (the others score no weight error, delay or false alarm).
ESTIMATING: tuple[str, ...] = ("estimated", "identified", "identified+exc")
#: What :func:`summary` reports: (campaign metric, column title, factor to the shown unit).
SHOWN: tuple[tuple[str, str, float], ...] = (
    ("weight_error_first_phase", "weight error at the end of the first phase", 1.0),
    ("weight_error_settled", "weight error 10 s after the last change", 1.0),
    ("weight_error_end", "at the end", 1.0),
    ("false_alarms", "false alarms", 1.0),
    ("rms_error_after_5s", "RMS position [cm]", 100.0),
    ("peak_utilisation", "peak utilisation", 1.0),
)


def _span(scenario: str, duration: float | None) -> float:
    """``duration``, or the scenario's own if that is shorter (None: the scenario's)."""
    own = scenarios.get(scenario).duration
    return own if duration is None else min(duration, own)


def grid(
    seeds: Sequence[int] = (1, 2, 3, 4, 5),
    *,
    cases: Sequence[str] = CASES,
    configs: Sequence[str] = tuple(CONFIGS),
    conditions: Sequence[str] = ("lab-tank",),
    allocators: Sequence[str] = ("linf",),
    duration: float | None = 30.5,
    dt: float = 0.01,
) -> list[CampaignRun]:
    """Every (case, conditions, allocator, config, seed) run, seed by seed (a study cut short has whole
    seeds first); each run lasts ``duration`` s or its scenario's duration if shorter (None: the
    scenario's). Names are checked before any run."""
    unknown = [c for c in configs if c not in CONFIGS]
    if unknown:
        raise ValueError(f"unknown config(s) {', '.join(unknown)}; valid: {', '.join(CONFIGS)}")
    runs = []
    for seed in seeds:
        for case in cases:
            span = _span(case, duration)
            runs += [
                CampaignRun(case, where, seed, None, allocator, CONFIGS[c][0], dt, span, CONFIGS[c][1])
                for where in conditions
                for allocator in allocators
                for c in configs
            ]
    return runs


def _config(knowledge: str, excited: bool) -> str:
    return next(name for name, value in CONFIGS.items() if value == (knowledge, bool(excited)))


def _labelled(results: pd.DataFrame) -> pd.DataFrame:
    """The campaign's rows with ``vehicle`` and ``config`` columns."""
    frame = results.copy()
    frame["vehicle"] = [scenarios.get(name).vehicle for name in frame["scenario"]]
    frame["config"] = [
        _config(k, e) for k, e in zip(frame["fault_knowledge"], frame["excitation"], strict=True)
    ]
    return frame


def _range(values: pd.Series, factor: float = 1.0) -> str:
    data = factor * values.dropna().astype(float)
    if data.empty:
        return ""
    text = f"{cell_text(data.median(), 3)} [{cell_text(data.min(), 3)}, {cell_text(data.max(), 3)}]"
    if data.min() == data.max():
        text = cell_text(data.median(), 3)
    return text if data.size == values.size else f"{text} ({values.size - data.size} missing)"


def _delays(group: pd.DataFrame) -> str:
    """Per fault onset: the median [min, max] detection delay over the group's runs; "missed" counted."""
    per_onset: dict[tuple[int, float], list[float]] = {}
    for onsets in group["onsets"]:
        for onset in onsets:
            delay = math.inf if onset["delay"] is None else float(onset["delay"])
            per_onset.setdefault((int(onset["thruster"]), float(onset["onset"])), []).append(delay)
    parts = []
    for (thruster, start), delays in sorted(per_onset.items(), key=lambda item: item[0][1]):
        found = pd.Series([d for d in delays if math.isfinite(d)], dtype=float)
        missed = len(delays) - found.size
        text = _range(found) if found.size else ""
        text = f"{text} ({missed} of {len(delays)} missed)" if missed and found.size else text or "missed"
        parts.append(f"T{thruster} at {start:g} s: {text}")
    return "; ".join(parts)


def summary(results: pd.DataFrame) -> pd.DataFrame:
    """Median [min, max] over seeds of each :data:`SHOWN` metric and the detection delay per onset, per
    vehicle, scenario, conditions, allocator and config; the seeds listed. The estimator's numbers are
    left empty for the configs that do not estimate."""
    frame = _labelled(results)
    keys = ["vehicle", "scenario", "conditions", "allocator", "config"]
    rows = []
    for cell, group in frame.groupby(keys, sort=False):
        row: dict[str, Any] = dict(zip(keys, cell, strict=True))
        row["seeds"] = ", ".join(str(s) for s in sorted(group["seed"]))
        estimating = row["config"] in ESTIMATING
        for metric, title, factor in SHOWN:
            if metric in ("rms_error_after_5s", "peak_utilisation") or estimating:
                row[title] = _range(group[metric], factor)
            else:
                row[title] = ""
        row["detection delay [s] per onset"] = _delays(group) if estimating else ""
        rows.append(row)
    return pd.DataFrame(rows)


def excitation_cost(results: pd.DataFrame) -> pd.DataFrame:
    """Per case, conditions and allocator: RMS position error with true weights, excitation on over off,
    per seed (median, min, max, count)."""
    frame = _labelled(results)
    keys = ["vehicle", "scenario", "conditions", "allocator", "seed"]
    true = frame[frame.config == "true"].set_index(keys).rms_error_after_5s
    excited = frame[frame.config == "true+exc"].set_index(keys).rms_error_after_5s
    ratio = (excited / true).dropna().rename("rms_ratio").reset_index()
    return ratio.groupby(keys[:-1]).rms_ratio.agg(["median", "min", "max", "count"]).reset_index()


def markdown(results: pd.DataFrame) -> str:
    """The study's table (:func:`summary`) with what it ran, for summary.md, the README and reproduce."""
    durations = sorted({f"{d:g}" for d in results["run_duration"]})
    return "\n".join(
        [
            f"Cascaded controller, RK4 at dt = {results['dt'].iloc[0]:g} s, runs of "
            f"{' / '.join(durations)} s; median [min, max] over the seeds listed; weight error = "
            "max_i |w_hat_i - w_i|; an onset is a true loss crossing "
            f"{campaigns.DETECT_LOSS:g}, a false alarm a detection of a thruster whose true loss is below "
            f"{campaigns.CLEAR_LOSS:g}; RMS position from {campaigns.SETTLE:g} s on.",
            "",
            markdown_table(summary(results)),
            "",
        ]
    )


def figure(
    scenario: str,
    path: Path,
    *,
    seed: int = 1,
    conditions: str = "lab-tank",
    allocator: str = "linf",
    duration: float | None = 30.5,
) -> Path:
    """Estimated weights against the truth over time, ``estimated`` and ``identified+exc``, one run each
    (run here: a figure needs the whole trace, which the campaign's records do not keep)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = ("estimated", "identified+exc")
    span = _span(scenario, duration)
    vehicle = scenarios.get(scenario).vehicle
    fig, axes = plt.subplots(1, len(panels), figsize=(5 * len(panels), 3.6), sharey=True, squeeze=False)
    for axis, config in zip(axes[0], panels, strict=True):
        knowledge, excited = CONFIGS[config]
        run = simulate(
            scenario,
            allocator=allocator,
            conditions=conditions,
            fault_knowledge=knowledge,
            seed=seed,
            duration=span,
            excitation=EXCITATION[vehicle] if excited else None,
        )
        m = int(run.attrs["thrusters"])
        for i in range(m):
            (line,) = axis.plot(run.t, run[f"w_hat_{i + 1}"], lw=1.2, label=f"w_hat_{i + 1}")
            axis.plot(run.t, run[f"weight_{i + 1}"], ls="--", lw=0.9, color=line.get_color())
        axis.set_title(config)
        axis.set_xlabel("t [s]")
        axis.set_ylim(-0.05, 1.1)
    axes[0][0].set_ylabel("weight (dashed: truth)")
    axes[0][-1].legend(fontsize=7, ncol=2, loc="lower left")
    fig.suptitle(f"{vehicle}, {scenario}, {conditions}, {allocator}, seed {seed}")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def write(results: pd.DataFrame, out: Path) -> list[Path]:
    """results.csv, summary.csv, excitation_cost.csv and summary.md, each written atomically."""
    return [
        atomic.write_csv(results.drop(columns=["detections", "onsets"]), out / "results.csv"),
        atomic.write_csv(summary(results), out / "summary.csv"),
        atomic.write_csv(excitation_cost(results), out / "excitation_cost.csv"),
        atomic.write_text(
            out / "summary.md", f"# Estimation study (issue 18)\n\n{len(results)} runs. " + markdown(results)
        ),
    ]


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    parser.add_argument("--out", type=Path, default=Path("results/estimation"))
    parser.add_argument("--conditions", nargs="+", default=["lab-tank"])
    parser.add_argument("--allocator", nargs="+", default=["linf"])
    parser.add_argument("--duration", type=float, default=30.5)
    parser.add_argument("--configs", nargs="+", default=list(CONFIGS), choices=list(CONFIGS))
    parser.add_argument("--cases", nargs="+", default=list(CASES), choices=scenarios.names())
    parser.add_argument(
        "--jobs", "--workers", type=int, default=None, help="worker processes (default: all cores)"
    )
    parser.add_argument("--no-figures", action="store_true", help="no weight figures (they run 2 runs each)")
    args = parser.parse_args(argv)
    runs = grid(
        args.seeds,
        cases=args.cases,
        configs=args.configs,
        conditions=args.conditions,
        allocators=args.allocator,
        duration=args.duration,
    )
    done = campaigns.run_campaign(runs, args.out, jobs=args.jobs, progress=True)
    write(done.results, args.out)
    with pd.option_context("display.width", 250, "display.max_columns", 40, "display.max_colwidth", 60):
        print(summary(done.results).T.to_string())
        print(excitation_cost(done.results).to_string(index=False))
    print(
        f"{len(done.results)} runs ({done.computed} computed, {done.reused} reused) in {done.seconds:.0f} s"
    )
    if not args.no_figures:
        for case in (c for c in args.cases if c in ("circle", "helix")):
            figure(case, args.out / f"weights_{case}.png", seed=args.seeds[0], duration=args.duration)


if __name__ == "__main__":
    main()
