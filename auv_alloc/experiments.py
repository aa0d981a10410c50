"""Every vehicle's experiments as files: what ``auv-alloc simulate`` and ``auv-alloc reproduce`` write.

One module, parameterised by vehicle: each vehicle has a :class:`Study` (:data:`STUDIES`; Odin's is the
paper's, the BlueROV2 Heavy's ours). Data first, then functions that run it and write files, each
returning what it wrote:

* :func:`figure_runs`: the :class:`~auv_alloc.runs.RunSpec` s one scenario's figures compare: with and
  without fault accommodation on a faulted scenario (circle and sinusoid, Figs. 9-14; the Heavy's four),
  the study's controllers on a healthy one (``comparison``, Fig. 15; the ``-healthy`` twins);
  :func:`auv_alloc.runs.simulate_runs` runs them;
* :func:`write_scenario`: one time-series CSV per run, ``metrics.csv`` (:func:`scenario_table`) and the
  scenario's figures (``closedloop.plots.scenario_figures``);
* :func:`write_tables`: Tables 1-2 next to the published values (the benchmark's files:
  :func:`benchmarks.files.write_benchmark`);
* :func:`study_runs`, :func:`study_table`, :func:`healthy_table`, :func:`reproduce_section`: the Heavy's
  study, every faulted scenario through ``linf``, ``qp``, ``hybrid`` and without accommodation, each with
  and without the rate-limit box, and its section of ``index.md``;
* :func:`reproduce_campaign`: the Heavy's campaign (:func:`benchmarks.campaign.heavy_grid`, 576 runs
  over seeds and conditions), resumable, and its part of ``index.md``; :func:`reproduce` runs it only
  when asked (``campaign=True``, ``auv-alloc reproduce --campaign``), since it takes hours where the
  rest takes minutes (README, "Heavy campaign");
* :func:`reproduce`: all of the above, the T_m sweep of :mod:`auv_alloc.claims` and ``index.md``, which
  puts every figure and table next to what the paper reports (Sec. 4.3 and Sec. 5, quoted), and states
  each Sec. 5 claim over the T_m range where it holds, ideal and in a lab tank; then the Heavy's section.

Conditions of the Heavy's numbers: vehicle ``bluerov2-heavy`` (``plant.vehicles.bluerov2_heavy``), RK4 at
dt = 0.01 s, ideal conditions (the controller sees the true state, the allocator the true weights when it
accommodates), controller ``cascaded`` unless named, the scenario's own duration. Runs are deterministic;
the only seeded allocator, ``hybrid`` (QPSO), gets seed 0 (``closedloop.simulate``'s default), so one run
per configuration is the whole sample. Errors are taken over the window t >= :data:`TRANSIENT` s, after
the initial transient and from the first fault on (the faults start at 10 s).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

import controllers
from allocators.registry import allocator_class
from auv_alloc import claims, tables
from auv_alloc.runs import RunSpec, simulate_runs, slug
from benchmarks import campaign as campaigns
from benchmarks import estimation_study, runner, summary
from benchmarks.cases import build_cases
from benchmarks.files import write_benchmark
from benchmarks.markdown import cell_text, markdown_table, with_units
from benchmarks.runner import worker_count
from closedloop import metrics, scenarios
from closedloop.schema import Columns
from plant import vehicles
from plant.parameters import ODIN

#: The paper's allocation strategy (Fig. 6), used with fault accommodation unless told otherwise.
PAPER_ALLOCATOR = "hybrid"
#: Without fault accommodation: the pseudo-inverse of the healthy B (the allocator believes W = I).
UNACCOMMODATED_ALLOCATOR = "pinv"
#: The allocators ``compare=True`` runs with fault accommodation: the paper's and the exact l-infinity one.
COMPARED_ALLOCATORS: tuple[str, ...] = ("hybrid", "linf")
#: Sec. 5.3's controllers: the proposed one, the two baselines, and the proposed one without its filter.
CONTROLLERS: tuple[str, ...] = ("cascaded", "adaptive", "rbf-nn", "backstepping-smc")

#: The window of every error: t >= TRANSIENT [s] (the initial offset has decayed; the faults start here).
TRANSIENT = 10.0
#: Fault accommodation through these allocators (``linf`` first: the default).
ACCOMMODATING: tuple[str, ...] = ("linf", "qp", "hybrid")
#: Without fault accommodation: the healthy B's pseudo-inverse, told W = I.
UNACCOMMODATED = "pinv"
#: The healthy twins run these controllers.
HEALTHY_CONTROLLERS: tuple[str, ...] = ("cascaded", "pid")
#: The faulted scenarios of the study; ``helix-fast`` is the demanding variant.
STUDY_SCENARIOS: tuple[str, ...] = ("helix", "lawnmower", "station-keeping", "helix-fast")
#: The healthy runs of the study: each of these scenarios with each of :data:`HEALTHY_CONTROLLERS`.
HEALTHY_SCENARIOS: tuple[str, ...] = ("helix-healthy", "helix-fast-healthy")
#: What the Heavy section's conditions paragraph says.
HEAVY_CONDITIONS = (
    "vehicle bluerov2-heavy, RK4 at dt = 0.01 s, ideal sensing (true state; the true weights when "
    "accommodating), controller cascaded unless named, deterministic runs (hybrid's QPSO seed 0: one "
    "run per configuration)"
)


@dataclass(frozen=True)
class Study:
    """What one vehicle's figures compare: the allocators with fault accommodation (the first the
    default), the one told W = I without it, and the controllers of its healthy scenarios."""

    accommodating: tuple[str, ...]
    blind: str
    controllers: tuple[str, ...]


#: Per vehicle (``plant.vehicles`` name): Odin's is the paper's; the Heavy's our study (module docstring).
STUDIES: dict[str, Study] = {
    "odin": Study(COMPARED_ALLOCATORS, UNACCOMMODATED_ALLOCATOR, CONTROLLERS),
    "bluerov2-heavy": Study(ACCOMMODATING, UNACCOMMODATED, HEALTHY_CONTROLLERS),
}


def study_of(scenario: str) -> Study:
    """The :class:`Study` of the vehicle ``scenario`` is written for."""
    return STUDIES[scenarios.get(scenario).vehicle]


Runs = Mapping[str, pd.DataFrame]
#: The attrs of a run that say what it was, first in :func:`metrics_table`.
IDENTITY: tuple[str, ...] = ("scenario", "controller", "allocator", "fault_knowledge")


# -- which runs a scenario's figures need --------------------------------------------------------------


def is_faulted(scenario: str) -> bool:
    """Whether ``scenario`` has a fault (any true weight below 1 at any time)."""
    return bool(np.any(np.asarray(scenarios.get(scenario).faults.weights) < 1.0))


def _label(base: str, rate_box: bool) -> str:
    return f"{base}, rate box" if rate_box else base


def check_vehicle(scenario: str, vehicle: str | None) -> vehicles.Vehicle:
    """The vehicle ``scenario`` runs on (its own by default); ``ValueError`` if it cannot run it."""
    case = scenarios.get(scenario)
    chosen = vehicles.get(case.vehicle if vehicle is None else vehicle)
    if chosen.dofs != case.dofs or chosen.thruster_count != case.faults.thrusters:
        raise ValueError(
            f"scenario {scenario!r} is a {case.dofs}-DOF scenario for {case.faults.thrusters} thrusters; "
            f"vehicle {chosen.name!r} has {chosen.dofs} DOF and {chosen.thruster_count} thrusters"
        )
    return chosen


def figure_runs(
    scenario: str,
    *,
    allocator: str | None = None,
    controller: str | None = None,
    accommodated: bool = True,
    compare: bool = False,
    duration: float | None = None,
    rate_box: bool = False,
    vehicle: str | None = None,
) -> tuple[RunSpec, ...]:
    """The runs ``scenario``'s figures compare, on any vehicle; every argument is checked before any run.

    A faulted scenario (circle, sinusoid; the Heavy's four): the ``controller`` (default ``cascaded``)
    with fault accommodation through ``allocator`` (default: the vehicle's :class:`Study`, ``hybrid`` on
    Odin as the paper, ``linf`` on the Heavy) and without it, where the allocator (default ``pinv``) is
    told the thrusters are healthy. ``accommodated=False`` keeps only the run without; ``compare=True``
    runs every accommodating allocator of the study (``allocator`` first, if given). A healthy scenario
    (``comparison``, Fig. 15; the Heavy's ``-healthy`` twins): each of the study's controllers (or only
    ``controller``) through ``allocator``; it has no fault to accommodate, so ``accommodated=False`` and
    ``compare=True`` are errors there. ``rate_box`` gives every run the per-call rate-limit box (labels
    end in ``, rate box``); ``vehicle`` runs the scenario on another vehicle of its kind.
    """
    chosen = check_vehicle(scenario, vehicle)
    study = study_of(scenario)
    valid = controllers.names(chosen.parameters)
    if controller is not None and controller not in valid:
        raise ValueError(
            f"unknown controller {controller!r} for vehicle {chosen.name!r}; valid names: {', '.join(valid)}"
        )
    if allocator is not None:
        allocator_class(allocator)  # UnknownAllocatorError naming the valid allocators
    if duration is not None and not duration > 0.0:
        raise ValueError(f"duration must be positive, got {duration!r}")

    def spec(label: str, name: str, control: str, knowledge: str) -> RunSpec:
        return RunSpec(
            scenario, _label(label, rate_box), name, control, knowledge, rate_box, duration, vehicle
        )

    if not is_faulted(scenario):
        if compare or not accommodated:
            faulted = [name for name in scenarios.names(scenarios.get(scenario).vehicle) if is_faulted(name)]
            raise ValueError(
                f"scenario {scenario!r} has no fault: --no-fa and --compare apply to the faulted scenarios "
                f"({', '.join(faulted)})"
            )
        name = allocator or study.accommodating[0]
        chosen_controllers = study.controllers if controller is None else (controller,)
        return tuple(spec(c, name, c, "true") for c in chosen_controllers)
    control = controller or "cascaded"
    accommodating = [allocator or study.accommodating[0]]
    if compare:
        accommodating += [name for name in study.accommodating if name not in accommodating]
    blind = allocator if allocator is not None and not accommodated else study.blind
    specs = [spec(f"with FA ({a})", a, control, "true") for a in accommodating]
    without = spec(f"without FA ({blind})", blind, control, "none")
    return (*(specs if accommodated else ()), without)


#: Study configurations that are another's run by construction, so not run twice: (allocator, rate box)
#: -> the allocator whose run they are. ``hybrid`` takes static bounds only; given the rate box it calls
#: the very exact LP in the box that ``linf`` calls (``allocators/qpso_based.py``), so its run is linf's
#: thrust for thrust (``tests/test_bluerov2.py``). Running it costs as much as linf's LP run.
SHARED: dict[tuple[str, bool], str] = {("hybrid", True): "linf"}


def study_runs(duration: float | None = None, *, shared: bool = True) -> tuple[RunSpec, ...]:
    """The study: per faulted scenario, each accommodating allocator and ``pinv``, without and with the box;
    then each healthy scenario with each controller. ``duration`` shortens every run (a smoke test);
    ``shared``: leave out the configurations of :data:`SHARED` (:func:`study_table` fills them in)."""
    faulted = [
        spec
        for scenario in STUDY_SCENARIOS
        for rate_box in (False, True)
        for spec in figure_runs(scenario, compare=True, duration=duration, rate_box=rate_box)
        if not (shared and (spec.allocator, spec.rate_box) in SHARED)
    ]
    healthy = [spec for scenario in HEALTHY_SCENARIOS for spec in figure_runs(scenario, duration=duration)]
    return (*faulted, *healthy)


# -- running them ---------------------------------------------------------------------------------------


# -- writing a scenario ---------------------------------------------------------------------------------


def metrics_table(runs: Runs) -> pd.DataFrame:
    """One row per run: label, scenario, controller, allocator, fault_knowledge, then every metric."""
    rows = []
    for label, run in runs.items():
        identity = {key: run.attrs[key] for key in IDENTITY}
        rows.append({"label": label, **identity, "duration": len(run) * run.attrs["dt"], **metrics(run)})
    return pd.DataFrame(rows)


def scenario_table(scenario: str, runs: Runs) -> pd.DataFrame:
    """The ``metrics.csv`` of ``scenario``'s runs: :func:`metrics_table` (the paper's final 20 s) for
    Odin's scenarios, :func:`window_table` (t >= :data:`TRANSIENT`, cm and degrees) for 6-DOF ones."""
    return metrics_table(runs) if scenarios.get(scenario).dofs == 3 else window_table(runs)


def console_table(scenario: str, runs: Runs) -> pd.DataFrame:
    """What ``auv-alloc simulate`` prints for ``scenario``'s runs, headed with units and windows."""
    if scenarios.get(scenario).dofs == 6:
        return window_console(window_table(runs))
    first = next(iter(runs.values()))
    duration = len(first) * float(first.attrs["dt"])
    return paper_console(metrics_table(runs), duration)


def paper_console(table: pd.DataFrame, duration: float, window: float = 20.0) -> pd.DataFrame:
    """The columns ``simulate`` prints for Odin's runs (``table``: :func:`metrics_table`'s).

    ``duration`` [s] is the runs' length, which the metrics' ``window`` (their default, the final 20 s)
    cannot exceed. The last column answers "did the vehicle get what the controller asked?": the share
    of steps whose applied force missed the demand.
    """
    last = f"last {min(window, duration):g} s"
    return pd.DataFrame(
        {
            "run": table["label"],
            f"RMS position error, {last} [m]": table["rms_position_error"],
            f"max position error, {last} [m]": table["max_position_error"],
            "into the 5 cm band [s]": table["time_to_band"],
            "peak thrust max_i abs(T_i) [T_m]": table["peak_thrust"],
            f"demand not delivered, all {duration:g} s [% of steps]": 100.0 * table["unapplied_fraction"],
        }
    )


def write_scenario(
    scenario: str, runs: Runs, directory: str | Path, *, series: bool = True, draw: bool = True
) -> list[Path]:
    """``<slug(label)>.csv`` per run (``series``), ``metrics.csv`` (:func:`scenario_table`) and, with
    ``draw``, the scenario's figures (``closedloop.plots.scenario_figures``: Figs. 9-15, or the 6-DOF
    four; matplotlib is needed only then)."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    if series:
        for label, run in runs.items():
            path = out / f"{slug(label)}.csv"
            run.to_csv(path, index=False)
            written.append(path)
    path = out / "metrics.csv"
    scenario_table(scenario, runs).to_csv(path, index=False)
    written.append(path)
    if not draw:
        return written
    from closedloop import plots as figures  # matplotlib, the optional 'plots' extra, only when drawing

    return written + figures.scenario_figures(scenario, runs, out)


# -- what a 6-DOF run measured --------------------------------------------------------------------------


def settled(run: pd.DataFrame) -> dict[str, float]:
    """:func:`closedloop.metrics` over t >= :data:`TRANSIENT` (the whole run if it is not longer), plus
    ``window_start`` [s], and over the same window ``at_bound_fraction`` (steps with a commanded thrust
    at its bound) and ``unmet_window_fraction`` (steps the allocator reports its demand not met, under
    the weights it is told).

    ``closedloop.metrics``' ``unapplied_fraction`` is not used: with the thrusters' lag the applied force
    differs from the demand on nearly every step, faults or not."""
    t = run["t"].to_numpy()
    dt = float(run.attrs["dt"])
    duration = t[-1] + dt
    window = duration - TRANSIENT if duration > TRANSIENT + dt / 2 else None
    start = TRANSIENT if window is not None else 0.0
    inside = t >= start - 1e-9
    return {
        **metrics(run, window=window),
        "window_start": start,
        "unmet_window_fraction": float(np.mean(~run["feasible"].to_numpy(dtype=bool)[inside])),
    }


#: Study table column -> (metric key, factor to the column's unit).
ERROR_COLUMNS: dict[str, tuple[str, float]] = {
    "rms_position_cm": ("rms_position_error", 100.0),
    "max_position_cm": ("max_position_error", 100.0),
    "rms_roll_deg": ("rms_roll_error", 180.0 / math.pi),
    "max_roll_deg": ("max_roll_error", 180.0 / math.pi),
    "rms_pitch_deg": ("rms_pitch_error", 180.0 / math.pi),
    "max_pitch_deg": ("max_pitch_error", 180.0 / math.pi),
    "rms_yaw_deg": ("rms_yaw_error", 180.0 / math.pi),
    "max_yaw_deg": ("max_yaw_error", 180.0 / math.pi),
}


def _row(run: pd.DataFrame) -> dict[str, object]:
    found = settled(run)
    window = run["t"].to_numpy() >= found["window_start"] - 1e-9
    return {
        "scenario": run.attrs["scenario"],
        "controller": run.attrs["controller"],
        "allocator": run.attrs["allocator"],
        "fault_knowledge": str(run.attrs["fault_knowledge"]),
        "rate_box": bool(run.attrs["rate_box"]),
        **{column: factor * found[key] for column, (key, factor) in ERROR_COLUMNS.items()},
        "peak_thrust": float(np.max(np.abs(run[list(Columns.of(run).per_thruster("thrust"))][window]))),
        "at_bound_percent": 100.0 * found["at_bound_fraction"],
        "unmet_percent": 100.0 * found["unmet_window_fraction"],
        "time_to_band_s": found["time_to_band"],
        "vehicle": run.attrs["vehicle"],
        "dt_s": float(run.attrs["dt"]),
        "window": f"t >= {found['window_start']:g} s",
        "sensing": str(run.attrs["conditions"]),
        "seed": run.attrs["seed"],
        "wall_time_s": float(run.attrs.get("wall_time", math.nan)),
    }


def _attitude(table: pd.DataFrame, stat: str) -> list[str]:
    """Per row, ``<stat>`` roll / pitch / yaw [deg] as one cell, 3 significant digits each."""
    return [
        " / ".join(f"{row[f'{stat}_{a}_deg']:.3g}" for a in ("roll", "pitch", "yaw"))
        for _, row in table.iterrows()
    ]


def window_console(table: pd.DataFrame) -> pd.DataFrame:
    """The columns ``auv-alloc simulate`` prints for 6-DOF runs (``table``: :func:`window_table`'s)."""
    window = table["window"].iloc[0] if len(table) else ""
    return pd.DataFrame(
        {
            "run": table["label"],
            f"RMS position, {window} [cm]": table["rms_position_cm"],
            "max position [cm]": table["max_position_cm"],
            "max roll / pitch / yaw [deg]": _attitude(table, "max"),
            "peak abs(T), same window": table["peak_thrust"],
            "a thrust at a static bound [% steps]": table["at_bound_percent"],
            "allocator: demand unmet [% steps]": table["unmet_percent"],
        }
    )


def window_table(runs: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """One row per 6-DOF run: label, what it was, its errors over t >= :data:`TRANSIENT` in cm and
    degrees, its conditions (the Heavy's ``metrics.csv``)."""
    return pd.DataFrame([{"label": label, **_row(run)} for label, run in runs.items()])


def study_table(runs: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """The study's faulted runs (:func:`study_runs`), one row each, by scenario, box and allocator.

    A configuration of :data:`SHARED` that was not run gets its sharer's row, ``note`` saying so.
    """
    rows = [{**_row(run), "note": ""} for run in runs if is_faulted(str(run.attrs["scenario"]))]
    have = {(row["scenario"], row["allocator"], row["rate_box"]) for row in rows}
    for row in list(rows):
        for (allocator, box), sharer in SHARED.items():
            own = (row["allocator"], row["rate_box"]) == (sharer, box)
            if own and (row["scenario"], allocator, box) not in have:
                note = f"{sharer}'s run: the same exact LP in the box"
                rows.append({**row, "allocator": allocator, "wall_time_s": 0.0, "note": note})
    table = pd.DataFrame(rows)
    if table.empty:
        return table
    rank = {name: i for i, name in enumerate((*ACCOMMODATING, UNACCOMMODATED))}
    scenarios = {name: i for i, name in enumerate(dict.fromkeys(table["scenario"]))}
    keys = pd.DataFrame(
        {
            "scenario": table["scenario"].map(scenarios),
            "box": table["rate_box"],
            "allocator": table["allocator"].map(lambda a: rank.get(a, len(rank))),
        }
    )
    order = keys.sort_values(["scenario", "box", "allocator"], kind="stable").index
    return table.loc[order].reset_index(drop=True)


def healthy_table(runs: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """The study's healthy runs, one row each."""
    return pd.DataFrame([_row(run) for run in runs if not is_faulted(str(run.attrs["scenario"]))])


def _method(row: pd.Series) -> str:
    if row["fault_knowledge"] == "none":
        return f"none ({row['allocator']}, W = I)"
    sharer = SHARED.get((str(row["allocator"]), bool(row["rate_box"])))
    return f"{row['allocator']} (= {sharer})" if sharer and row.get("note") else str(row["allocator"])


def study_markdown(table: pd.DataFrame) -> str:
    """The study table as markdown: errors [cm, deg] over the window, per scenario, method and box."""
    shown = pd.DataFrame(
        {
            "scenario": table["scenario"],
            "accommodation": table.apply(_method, axis=1),
            "rate box": table["rate_box"].map({True: "yes", False: "no"}),
            "RMS pos [cm]": table["rms_position_cm"],
            "max pos [cm]": table["max_position_cm"],
            "RMS roll / pitch / yaw [deg]": _attitude(table, "rms"),
            "max roll / pitch / yaw [deg]": _attitude(table, "max"),
            "peak abs(T)": table["peak_thrust"],
            "at a static bound [% steps]": table["at_bound_percent"],
            "allocator: demand unmet [% steps]": table["unmet_percent"],
        }
    )
    return markdown_table(shown, digits=3)


def healthy_markdown(table: pd.DataFrame) -> str:
    """The healthy runs as markdown: position and attitude errors over the window, per controller."""
    shown = pd.DataFrame(
        {
            "scenario": table["scenario"],
            "controller": table["controller"],
            "allocator": table["allocator"],
            "RMS pos [cm]": table["rms_position_cm"],
            "max pos [cm]": table["max_position_cm"],
            "max roll / pitch / yaw [deg]": _attitude(table, "max"),
            "into the 5 cm band [s]": table["time_to_band_s"],
            "peak abs(T)": table["peak_thrust"],
        }
    )
    return markdown_table(shown, digits=3)


# -- tables and the benchmark ---------------------------------------------------------------------------


def write_tables(frame: pd.DataFrame, directory: str | Path) -> list[Path]:
    """:func:`auv_alloc.tables.paper_tables`' frame as ``paper_tables.csv`` and ``paper_tables.md``."""
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    csv, md = out / "paper_tables.csv", out / "paper_tables.md"
    vectors = {column: frame[column].map(lambda v: cell_text(v, digits=8)) for column in ("paper", "ours")}
    frame.assign(**vectors).to_csv(csv, index=False)
    md.write_text(tables.paper_tables_markdown(frame))
    return [csv, md]


# -- the index: our numbers next to the paper's words ---------------------------------------------------

#: Sec. 5's claims about each scenario's figures, quoted.
CLAIMS: dict[str, tuple[tuple[str, str], ...]] = {
    "circle": (
        (
            "Figs. 9-10",
            "the filter-designed tracking method with fault accommodation can quickly achieve the desired "
            "trajectory while the tracking method without fault accommodation cannot accomplish the "
            "tracking mission since the reconfigured control forces/moments cannot meet the desired "
            "control forces/moments",
        ),
        (
            "Figs. 9-10",
            "The fault accommodation method can achieve perfect tracking after the first 5 s. After 10 s, "
            "the fault thruster situation changes, therefore it needs an adjustment process while the "
            "filter-designed tracking method with fault accommodation can still achieve smooth tracking "
            "control.",
        ),
        (
            "Fig. 11",
            "At time 10 s, the fault accommodation method can reallocate the control forces rapidly and "
            "achieve precise tracking while not having a fault accommodation method does not achieve the "
            "desired control forces.",
        ),
    ),
    "sinusoid": (
        (
            "Figs. 12-13",
            "the proposed method with fault accommodation can quickly achieve the desired trajectory while "
            "the tracking method without fault accommodation cannot reach the trajectory and move along it "
            "in a limited time.",
        ),
        (
            "Figs. 12-13",
            "For the fault accommodation method, it can achieve quite good tracking results after the first "
            "10 s. Due to the varying velocities, there still exist small tracking errors, but they remain "
            "within an acceptable range.",
        ),
        (
            "Fig. 14",
            "After 10 s, fault accommodation method can reallocate the control forces rapidly and achieve "
            "precise tracking while the method with no fault accommodation has to catch the desired control "
            "forces smoothly.",
        ),
    ),
    "comparison": (
        (
            "Fig. 15",
            "it is clear to see that the proposed method has superior performance over the other two "
            "methods. Since the adaptive method and NN design have both updated a process, it will cause a "
            "computation burden and the weight tuning in the very beginning is a major problem in causing "
            "slow convergence.",
        ),
    ),
}
#: Sec. 4.3 on Tables 1-2 and what the benchmark measures beyond them, quoted.
TABLES_CLAIM = (
    "the solutions obtained by weighted pseudo-inverse still have some error in magnitude, while the QPSO "
    "algorithm can preserve the original magnitude within thruster limitations."
)
SECTIONS = {
    "circle": "Sec. 5.1, circular tracking (Figs. 9-11)",
    "sinusoid": "Sec. 5.2, sinusoid tracking (Figs. 12-14)",
    "comparison": "Sec. 5.3, comparison with other controllers (Fig. 15)",
}
#: index column -> measured number per scenario (keys of :func:`figure_numbers`).
INDEX_COLUMNS: dict[str, dict[str, str]] = {
    "circle": {
        "into the 5 cm band [s]": "time_to_band",
        "max error, t >= 5 s [m]": "max_error_after_5s",
        "max error, t > 10 s [m]": "max_error_after_10s",
        "RMS error, last 20 s [m]": "rms_position_error",
        "demand not applied [% steps]": "unapplied_percent",
        "max abs T_i commanded to a dead thruster": "dead_thrust",
    },
    "sinusoid": {
        "into the 5 cm band [s]": "time_to_band",
        "max error, t > 10 s [m]": "max_error_after_10s",
        "RMS error, last 20 s [m]": "rms_position_error",
        "demand not applied [% steps]": "unapplied_percent",
        "max abs T_i commanded to a dead thruster": "dead_thrust",
    },
    "comparison": {
        "into the 5 cm band [s]": "time_to_band",
        "IAE of position [m s]": "iae_position",
        "RMS error, last 20 s [m]": "rms_position_error",
        "max error, last 20 s [m]": "max_position_error",
        "allocator time [s]": "allocator_time",
        "run wall time [s] (controller, allocator, plant)": "wall_time",
    },
}
#: What a reader of Fig. 15 needs to know about our runs that the paper does not say.
COMPARISON_NOTES: dict[str, str] = {
    "rbf-nn": "rbf-nn runs the paper's gains (K_p = 9, K_v = 6) in SI units; against Odin's 187.5 kg they "
    "cannot hold the vehicle (see controllers.rbf_nn, which also gives gains of the vehicle's scale).",
    "backstepping-smc": "backstepping-smc is not in the paper: the proposed controller without its shunting "
    "filter (Eq. 2 instead of Eq. 4), to show what the filter costs or buys.",
}
BENCH_COLUMNS = ("allocator", "success_rate", "mean_magnitude_error", "mean_linf_gap", "time_sgm_us")


def figure_numbers(run: pd.DataFrame) -> dict[str, float]:
    """:func:`closedloop.metrics` of ``run`` and the few numbers index.md adds for the paper's claims.

    ``max_error_after_5s`` / ``_10s``: max e_pos for t >= 5 s / t > 10 s (NaN on shorter runs);
    ``unapplied_percent``: 100 x ``unapplied_fraction``; ``dead_thrust``: the largest |T_i| commanded to a
    thruster whose true weight is 0 (NaN if none is dead); ``wall_time``: of the run, in its process.
    """
    t, error = run["t"].to_numpy(), run["e_pos"].to_numpy()
    schema = Columns.of(run)
    dead = run[list(schema.per_thruster("weight"))].to_numpy() == 0.0
    thrust = np.abs(run[list(schema.per_thruster("thrust"))].to_numpy())
    found = metrics(run)
    return {
        **found,
        "max_error_after_5s": float(error[t >= 5.0].max()) if np.any(t >= 5.0) else math.nan,
        "max_error_after_10s": float(error[t > 10.0].max()) if np.any(t > 10.0) else math.nan,
        "unapplied_percent": 100.0 * found["unapplied_fraction"],
        "dead_thrust": float(thrust[dead].max()) if dead.any() else math.nan,
        "wall_time": float(run.attrs.get("wall_time", math.nan)),
    }


def _observations(scenario: str, runs: Runs) -> list[str]:
    """Sentences computed from the runs: the error ratio without / with FA, linf vs hybrid into the band."""
    numbers = {label: figure_numbers(run) for label, run in runs.items()}
    if scenario == "comparison":
        iae = {label: found["iae_position"] for label, found in numbers.items()}
        band = {label: np.nan_to_num(found["time_to_band"], nan=math.inf) for label, found in numbers.items()}
        return [
            f"Smallest integrated position error: {min(iae, key=iae.__getitem__)}; "
            f"first into the 5 cm band: {min(band, key=band.__getitem__)}.",
            *(note for label, note in COMPARISON_NOTES.items() if label in numbers),
        ]
    lines = []
    blind = next((label for label in numbers if label.startswith("without FA")), None)
    for label in numbers:
        if blind is not None and label.startswith("with FA"):
            ratio = numbers[blind]["rms_position_error"] / numbers[label]["rms_position_error"]
            lines.append(f"RMS error of the last 20 s, {blind} / {label}: {ratio:.0f}x.")
    bands = {
        a: numbers[f"with FA ({a})"]["time_to_band"]
        for a in COMPARED_ALLOCATORS
        if f"with FA ({a})" in numbers
    }
    if len(bands) == len(COMPARED_ALLOCATORS):
        first, second = sorted(bands, key=lambda a: np.nan_to_num(bands[a], nan=math.inf))
        lines.append(
            f"{first} enters the 5 cm band first ({cell_text(bands[first])} s, {second} "
            f"{cell_text(bands[second])} s). The two differ only while the demand is unattainable: hybrid "
            "truncates there (Eq. 13 and the T-approximation, Sec. 4.1), linf scales keeping the direction; "
            "once the demand is attainable both deliver it exactly (tests/test_closedloop.py::"
            "test_linf_and_hybrid_track_equally_once_the_demand_is_attainable)."
        )
    return lines


def index_markdown(
    tables_frame: pd.DataFrame,
    runs: Mapping[str, Runs],
    bench_results: pd.DataFrame,
    files: Sequence[Path],
    directory: Path,
    note: str = "",
    ranges: Mapping[str, Sequence[str]] | None = None,
) -> str:
    """index.md: Tables 1-2 (published and ours), each figure with Sec. 5's claims and our numbers.

    ``ranges``: per scenario, :func:`auv_alloc.claims.claims_markdown`'s lines (each claim over the T_m
    where it holds), printed under the quotes.
    """

    def link(path: Path) -> str:
        return path.relative_to(directory).as_posix()

    def image(path: Path) -> str:
        return f"![{path.stem}]({link(path)})"

    lines = ["# The paper, reproduced", ""]
    if note:
        lines += [note, ""]
    lines += [
        "## Tables 1-2 (Sec. 4.3): thrust allocation under faults",
        "",
        "`paper` is the published value, `ours` what the allocator computes for the same tau and W.",
        "",
        tables.paper_tables_markdown(tables_frame),
        "",
        f'> "{TABLES_CLAIM}" (Sec. 4.3)',
        "",
    ]
    for scenario, scenario_runs in runs.items():
        produced = {path.name: path for path in files if path.parent.name == scenario}
        lines += [f"## {SECTIONS[scenario]}", "", scenarios.get(scenario).description + ".", ""]
        lines += [image(path) for path in produced.values() if path.suffix == ".png"]  # in figure order
        lines += ["", "What the paper says:", ""]
        for where, quote in CLAIMS[scenario]:
            lines += [f'> "{quote}" ({where})', ""]
        columns = INDEX_COLUMNS[scenario]
        rows = [
            {"run": label, **{title: figure_numbers(run)[key] for title, key in columns.items()}}
            for label, run in scenario_runs.items()
        ]
        if ranges and scenario in ranges:
            lines += ["Where it holds (T_m sweep, [claims/claims.csv](claims/claims.csv)):", ""]
            lines += [*ranges[scenario], ""]
        first = next(iter(scenario_runs.values()))
        lines += [
            f"What we measure (T_m = {ODIN.max_thrust:g} N, dt = {first.attrs['dt']:g} s, "
            "ideal conditions; RMS and max over the final 20 s):",
            "",
            markdown_table(pd.DataFrame(rows)),
            "",
        ]
        lines += [f"- {sentence}" for sentence in _observations(scenario, scenario_runs)]
        csvs = [path for path in produced.values() if path.suffix == ".csv"]
        lines += ["", "Data: " + ", ".join(f"[{path.name}]({link(path)})" for path in csvs), ""]
    overall = summary.summarise(bench_results)
    bench_plots = [path for path in files if path.parent.name == "plots"]
    lines += [
        "## Allocator benchmark (beyond the paper)",
        "",
        f"{len(bench_results)} allocations: every allocator on every case (Odin's B, healthy, dead and "
        "partially faulty thrusters; grid, random, boundary and beyond-boundary demands). "
        "`success_rate`: attainable demands met to 1e-6; `mean_linf_gap`: ||T||_inf above the optimum.",
        "",
        markdown_table(with_units(overall[list(BENCH_COLUMNS)])),
        "",
        *(image(path) for path in bench_plots),
        "",
        "Full summaries: [summary.md](bench/summary.md), rows: [results.csv](bench/results.csv).",
        "",
    ]
    return "\n".join(lines)


# -- the BlueROV2 Heavy's section of the index ----------------------------------------------------------


#: Of a faulted scenario's study runs, those its figures draw (more lines would hide each other).
FIGURE_LABELS: tuple[str, ...] = ("with FA (linf)", "with FA (linf), rate box", "without FA (pinv)")


@dataclass(frozen=True)
class Section:
    """What :func:`reproduce_section` wrote and measured, and its part of ``index.md``."""

    directory: Path
    study: pd.DataFrame
    healthy: pd.DataFrame
    files: tuple[Path, ...]
    seconds: float
    runs: int
    figures: dict[str, tuple[Path, ...]] = field(default_factory=dict)

    def markdown(self, root: Path) -> str:
        """The "BlueROV2 Heavy" section of ``index.md``, links relative to ``root``."""
        return section_markdown(self, root)


def reproduce_section(
    directory: str | Path,
    *,
    jobs: int | None = None,
    duration: float | None = None,
    progress: bool = False,
    draw: bool = True,
) -> Section:
    """The study in ``directory``: ``study.csv`` / ``.md``, ``healthy.csv`` / ``.md``, per scenario
    ``metrics.csv`` and, with ``draw``, the figures of :data:`FIGURE_LABELS` (no time series: 9 MB a
    run; ``auv-alloc simulate`` writes them). ``duration`` shortens every run."""
    start = time.perf_counter()
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    specs = study_runs(duration)
    runs = simulate_runs(specs, jobs, progress=progress)
    study, healthy = study_table(runs), healthy_table(runs)
    files: list[Path] = []
    for name, table, text in (("study", study, study_markdown), ("healthy", healthy, healthy_markdown)):
        csv, md = out / f"{name}.csv", out / f"{name}.md"
        table.to_csv(csv, index=False)
        md.write_text(text(table) + "\n")
        files += [csv, md]
    drawn: dict[str, tuple[Path, ...]] = {}
    for scenario in (*STUDY_SCENARIOS, *HEALTHY_SCENARIOS):
        mine = {s.label: r for s, r in zip(specs, runs, strict=True) if s.scenario == scenario}
        shown = {label: mine[label] for label in FIGURE_LABELS if label in mine} or mine
        written = write_scenario(scenario, shown, out / scenario, series=False, draw=draw)
        drawn[scenario] = tuple(path for path in written if path.suffix == ".png")
        files += written
    return Section(out, study, healthy, tuple(files), time.perf_counter() - start, len(specs), drawn)


def _study_observations(study: pd.DataFrame) -> list[str]:
    """Sentences computed from the study table: what accommodation and the rate box changed."""
    lines = []
    for scenario, rows in study.groupby("scenario", sort=False):
        plain = rows[~rows["rate_box"]]
        best = plain[plain["fault_knowledge"] != "none"]
        blind = plain[plain["fault_knowledge"] == "none"].iloc[0]
        worst_fa = best["max_position_cm"].max()
        attitude = best[["max_roll_deg", "max_pitch_deg"]].to_numpy().max()
        blind_attitude = max(blind["max_roll_deg"], blind["max_pitch_deg"])
        helps = blind["max_position_cm"] > worst_fa and blind_attitude > attitude
        lines.append(
            f"{scenario}: accommodation {'helps' if helps else 'does not help'}: max position error "
            f"{cell(worst_fa)} cm at worst with accommodation, {cell(blind['max_position_cm'])} cm without; "
            f"max roll/pitch {cell(attitude)} deg against {cell(blind_attitude)} deg."
        )
        boxed = rows[rows["rate_box"] & (rows["allocator"] == "linf")]
        if len(boxed):
            before = cell(best[best["allocator"] == "linf"]["max_position_cm"].iloc[0])
            after = cell(boxed["max_position_cm"].iloc[0])
            change = (
                f"leaves it at {after} cm" if before == after else f"moves it from {before} cm to {after} cm"
            )
            lines.append(f"{scenario}: linf's max position error: the rate box {change}.")
    return lines


def cell(value: float) -> str:
    """A number as the section's sentences print it (3 significant digits)."""
    return f"{value:.3g}"


def section_markdown(section: Section, root: Path) -> str:
    """The index section: conditions, the study table, observations, healthy runs, figures, data links."""

    def link(path: Path) -> str:
        return path.relative_to(root).as_posix()

    data = [path for path in section.files if path.suffix == ".csv"]
    lines = [
        "## BlueROV2 Heavy in 6 DOF (beyond the paper)",
        "",
        f"{section.runs} runs in {section.seconds:.0f} s. Conditions: {HEAVY_CONDITIONS}. Errors over the "
        f"window t >= {TRANSIENT:g} s (after the initial transient; the faults start at 10 s): thruster 5 "
        "(vertical, bow starboard) dead from 10 s, thruster 1 (horizontal, bow starboard) at 50 % from "
        "20 s. `helix-fast` is our demanding variant (0.6 m/s instead of 0.15 m/s). Without "
        "accommodation, pinv is told W = I while the plant keeps its faults. Rate box: each step the "
        "allocator gets, as per-call bounds, the commands the thrusters' rate limit passes unclipped (the "
        "motors' thrust +- rate dt / (1 - exp(-dt / tau)), plant.thruster_dynamics.command_reach); hybrid "
        "takes static "
        "bounds only and then falls back to the exact LP in the box, so its boxed rows are linf's.",
        "",
        markdown_table_block(section.study, study_markdown),
        "",
        *(f"- {sentence}" for sentence in _study_observations(section.study)),
        "",
        "Healthy twins, cascaded and pid (same window):",
        "",
        markdown_table_block(section.healthy, healthy_markdown),
        "",
    ]
    for scenario, paths in section.figures.items():
        if paths:  # none without the figures (reproduce --no-plots)
            lines += [f"### {scenario}", "", *(f"![{path.stem}]({link(path)})" for path in paths), ""]
    lines += ["Data: " + ", ".join(f"[{link(path)}]({link(path)})" for path in data), ""]
    return "\n".join(lines)


def markdown_table_block(table: pd.DataFrame, render: Callable[[pd.DataFrame], str]) -> str:
    """``render(table)`` if the table has rows, else a note."""
    return "(no runs)" if table.empty else render(table)


# -- the BlueROV2 Heavy's campaign ----------------------------------------------------------------------

#: Where :func:`reproduce` puts the campaign, under its output directory.
CAMPAIGN_DIRECTORY = "campaign-heavy"


@dataclass(frozen=True)
class CampaignSection:
    """What a campaign step of :func:`reproduce` wrote (the Heavy's campaign, issue 18's study), how many
    runs it computed and reused, how long it took, and its section of ``index.md``: ``title`` and
    ``table`` (the campaign's summary in markdown)."""

    title: str
    directory: Path
    results: pd.DataFrame
    files: tuple[Path, ...]
    computed: int
    reused: int
    seconds: float
    table: str

    @classmethod
    def of(
        cls, title: str, directory: Path, done: campaigns.Campaign, files: list[Path], table: str
    ) -> CampaignSection:
        """The section of a finished campaign ``done`` run in ``directory``."""
        return cls(
            title, directory, done.results, tuple(files), done.computed, done.reused, done.seconds, table
        )

    def markdown(self, root: Path) -> str:
        """The campaign's part of ``index.md``: its summary table, links relative to ``root``."""
        links = ", ".join(
            f"[{p.relative_to(root).as_posix()}]({p.relative_to(root).as_posix()})" for p in self.files
        )
        return "\n".join(
            [
                f"## {self.title}",
                "",
                f"{len(self.results)} runs ({self.computed} computed, {self.reused} reused from "
                f"{(self.directory / 'runs').relative_to(root).as_posix()}) in {self.seconds:.0f} s.",
                "",
                self.table,
                f"Data: {links}",
                "",
            ]
        )


def reproduce_campaign(
    directory: str | Path, *, jobs: int | None = None, quick: bool = False, progress: bool = False
) -> CampaignSection:
    """The Heavy's campaign in ``directory`` (``runs/`` resumed: valid records are not run again):
    :func:`benchmarks.campaign.heavy_grid` at 5 seeds, or with ``quick`` its 36-run smoke test
    (:func:`~benchmarks.campaign.heavy_quick_grid`); ``results.csv``, ``summary.csv``, ``summary.md``."""
    out = Path(directory)
    grid = campaigns.heavy_quick_grid() if quick else campaigns.heavy_grid()
    done = campaigns.run_campaign(grid, out, jobs=jobs, progress=progress)
    files = campaigns.write_campaign(done, out, draw=False)
    table = campaigns.heavy_markdown(done.results).split("\n", 2)[2]
    return CampaignSection.of("BlueROV2 Heavy campaign (beyond the paper)", out, done, files, table)


# -- issue 18's estimation study -----------------------------------------------------------------------

#: Where :func:`reproduce` puts the estimation study, under its output directory.
ESTIMATION_DIRECTORY = "estimation"
#: The study's seeds (seed 0 tuned the excitation: :data:`benchmarks.campaign.EXCITATION`).
ESTIMATION_SEEDS = (1, 2, 3, 4, 5)


def reproduce_estimation(
    directory: str | Path,
    *,
    jobs: int | None = None,
    quick: bool = False,
    progress: bool = False,
    draw: bool = True,
) -> CampaignSection:
    """Issue 18's study in ``directory`` (``runs/`` resumed): :func:`benchmarks.estimation_study.grid` over
    :data:`ESTIMATION_SEEDS` in the lab tank behind ``linf``, or with ``quick`` its smoke test (Odin's
    circle and the Heavy's helix, 3 s, seed 1, with and without excitation); ``results.csv``,
    ``summary.csv``, ``excitation_cost.csv``, ``summary.md`` and (``draw``) the weights against the truth
    over time of one run per vehicle."""
    out = Path(directory)
    if quick:
        runs = estimation_study.grid(
            (1,), cases=("circle", "helix"), configs=("estimated", "identified+exc"), duration=3.0
        )
    else:
        runs = estimation_study.grid(ESTIMATION_SEEDS)
    done = campaigns.run_campaign(runs, out, jobs=jobs, progress=progress)
    files = estimation_study.write(done.results, out)
    if draw:
        duration = 3.0 if quick else 30.5
        files += [
            estimation_study.figure(case, out / f"weights_{case}.png", duration=duration)
            for case in ("circle", "helix")
        ]
    title = "Telling the thrusters apart: the estimation study (issue 18, beyond the paper)"
    return CampaignSection.of(title, out, done, files, estimation_study.markdown(done.results))


# -- everything -----------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Reproduction:
    """What :func:`reproduce` wrote (``index.md`` last) and how long it took."""

    files: tuple[Path, ...]
    seconds: float


def reproduce(
    directory: str | Path,
    *,
    jobs: int | None = None,
    duration: float | None = None,
    case_patterns: Sequence[str] | None = None,
    allocator_names: Sequence[str] | None = None,
    progress: bool = False,
    campaign: bool = False,
    estimation: bool = False,
    draw: bool = True,
) -> Reproduction:
    """Tables 1-2, Figs. 9-15 with metrics, the allocator benchmark, the BlueROV2 Heavy study
    (``bluerov2-heavy/``) and ``index.md`` in ``directory``.

    Circle and sinusoid run with fault accommodation through ``hybrid`` and ``linf`` and without it; the
    comparison runs :data:`CONTROLLERS`. ``duration`` shortens every run (default: the paper's),
    ``case_patterns`` / ``allocator_names`` narrow the benchmark (default: :func:`build_cases`' set, every
    allocator); ``jobs`` worker processes (default: all cores) run the closed-loop runs and the benchmark.
    ``progress`` shows progress bars on stderr (closed-loop runs, then benchmark cases). ``campaign``
    adds the Heavy's campaign (:func:`reproduce_campaign`, in :data:`CAMPAIGN_DIRECTORY`; its smoke test
    when ``duration`` is given), resumable, and its section of ``index.md``; ``estimation`` issue 18's
    study (:func:`reproduce_estimation`, in :data:`ESTIMATION_DIRECTORY`; its smoke test when ``duration``
    is given) and its section. ``draw=False`` writes every
    file but the figures (no PNG, and matplotlib is not imported: ``auv-alloc reproduce --no-plots``).
    """
    start = time.perf_counter()
    out = Path(directory)
    plan = {s: figure_runs(s, compare=s != "comparison", duration=duration) for s in SECTIONS}
    flat = [spec for specs in plan.values() for spec in specs]
    results = dict(zip(flat, simulate_runs(flat, jobs, progress=progress), strict=True))
    runs = {s: {spec.label: results[spec] for spec in specs} for s, specs in plan.items()}
    frame = tables.paper_tables()
    files = write_tables(frame, out / "tables")
    for scenario, scenario_runs in runs.items():
        files += write_scenario(scenario, scenario_runs, out / "closedloop" / scenario, draw=draw)
    cases = build_cases()
    if case_patterns:
        cases = cases.select(case_patterns)
        if not len(cases):
            raise ValueError(f"no case id matches {' '.join(case_patterns)}")
    sweep = runner.run(cases, allocator_names, jobs=jobs, progress=progress)
    files += write_benchmark(sweep.results, out / "bench", draw=draw)
    # the claims' T_m sweep; shortened runs (--quick) sweep T_m = 80 N only
    thrusts = claims.THRUSTS if duration is None else (claims.ESTIMATED_THRUST,)
    tank = claims.LAB_TANK_THRUSTS if duration is None else (claims.ESTIMATED_THRUST,)
    swept = claims.run_claims(
        out / "claims",
        jobs=jobs,
        thrusts=thrusts,
        duration=duration,
        lab_tank_thrusts=tank,
        progress=progress,
    )
    # each run record and its checksum (benchmarks.atomic)
    files += [*sorted((out / "claims" / "runs").glob("*.json*")), out / "claims" / "claims.csv"]
    heavy = reproduce_section(
        out / "bluerov2-heavy", jobs=jobs, duration=duration, progress=progress, draw=draw
    )
    files += heavy.files
    grid = (
        reproduce_campaign(out / CAMPAIGN_DIRECTORY, jobs=jobs, quick=duration is not None, progress=progress)
        if campaign
        else None
    )
    files += grid.files if grid is not None else ()
    study = (
        reproduce_estimation(
            out / ESTIMATION_DIRECTORY, jobs=jobs, quick=duration is not None, progress=progress, draw=draw
        )
        if estimation
        else None
    )
    files += study.files if study is not None else ()
    runs_note = "the paper's durations" if duration is None else f"every run shortened to {duration:g} s"
    drawn = "" if draw else "; no figures (--no-plots)"
    note = (
        f"Written by `auv-alloc reproduce` ({runs_note}, {len(cases)} benchmark cases, "
        f"jobs = {worker_count(jobs)}{drawn}) in {time.perf_counter() - start:.0f} s before this index."
    )
    index = out / "index.md"
    ranges = claims.claims_markdown(swept.results)
    paper = index_markdown(frame, runs, sweep.results, files, out, note, ranges)
    sections = [heavy.markdown(out), *(s.markdown(out) for s in (grid, study) if s is not None)]
    index.write_text(paper + "".join(sections))
    return Reproduction((*files, index), time.perf_counter() - start)
