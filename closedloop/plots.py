"""Figures of closed-loop runs, after Figs. 9-15 (PNG through matplotlib's Agg canvas, no pyplot).

Every ``draw_*`` function takes ``runs``, a mapping label -> DataFrame from :func:`closedloop.simulate`
(e.g. ``{"with FA": run_fa, "without FA": run_nofa}``), and returns the
:class:`~matplotlib.figure.Figure`; each ``plot_*`` function writes that figure as PNG and returns the
list of written paths. :data:`PAPER_FIGURES` says which figure belongs to which scenario;
:func:`scenario_figures` draws one scenario's, :func:`paper_figures` the whole set for Sec. 5.
No global matplotlib state is touched, so importing this module leaves a notebook's backend alone.

What the figures add to the paper's: every fault phase is marked and labelled, the first one too
(dashed vertical lines at the changes, the W in force written at the top of each phase), heading
errors are the run's, wrapped to [-pi, pi), the thrusts are labelled as *commanded* (a run with
``delivered_i`` columns also shows the delivered thrust), and Fig. 15 keeps its axes on the desired
path, saying which runs leave them.

6-DOF scenarios have their own four, :data:`VEHICLE_FIGURES`, drawn by the same
:func:`scenario_figures`: the track seen from above and from the side with the position error over
time (:func:`draw_track_views`), position and attitude errors (:func:`draw_pose_errors`), the
commanded thrust against the vehicle's asymmetric bounds (:func:`draw_thrust_bounds`) and the
delivered against the commanded thrust (:func:`draw_delivered`). Panels that compare share their
scales; tick labels are plain numbers (:func:`plain_ticks`), never ``10^n`` or an offset. A vehicle
that is not registered is passed in: ``scenario_figures(..., vehicle=mine)``.
"""

from __future__ import annotations

import itertools
import weakref
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from closedloop.schema import Columns

try:
    from matplotlib.axes import Axes
    from matplotlib.axis import Axis
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter, ScalarFormatter
except ImportError as exc:  # matplotlib is the optional 'plots' extra
    raise ImportError(
        "the closed-loop figures need matplotlib, the optional 'plots' extra: "
        "pip install 'auv-allocation[plots]'"
    ) from exc

Runs = Mapping[str, pd.DataFrame]
if TYPE_CHECKING:
    from plant.vehicles import Vehicle
#: The paper's colours: red with fault accommodation, blue without; further runs take the next ones.
COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink")
#: Fig. 15's track axes span the desired path plus this margin [m]; runs leaving it are named.
TRACK_MARGIN = 1.0


def plain_number(value: float, _position: object = None) -> str:
    """``value`` as a plain decimal tick label: ``0.00001``, ``0.5``, ``2``, ``100``, ``10,000``
    (at most 6 significant digits)."""
    if abs(value) >= 1000:
        return f"{value:,.0f}"
    return np.format_float_positional(value, precision=6, fractional=False, trim="-")


def plain_ticks(axis: Axis) -> None:
    """Plain decimal labels on ``axis`` (:func:`plain_number`), no offset text and no ``×10^n``.

    On a log axis the labelled ticks sit at 1, 2 and 5 per decade when the axis spans less than two
    decades (so a short axis is still labelled) and at the powers of ten otherwise; the minor ticks
    stay unlabelled.
    """
    if axis.get_scale() == "log":
        low, high = sorted(axis.get_view_interval())
        subs = (1.0, 2.0, 5.0) if low > 0 and high / low < 100 else (1.0,)
        axis.set_major_locator(LogLocator(base=10, subs=subs))
        axis.set_minor_formatter(NullFormatter())
        axis.set_major_formatter(FuncFormatter(plain_number))
        return
    formatter = ScalarFormatter(useOffset=False)
    formatter.set_scientific(False)
    axis.set_major_formatter(formatter)


def _coloured(runs: Runs) -> Iterator[tuple[str, tuple[str, pd.DataFrame]]]:
    """(colour, (label, run)) for every run: the colours repeat rather than runs being dropped."""
    return zip(itertools.cycle(COLOURS), runs.items())


def _widths(count: int) -> list[float]:
    """Line widths from thick to thin, so a run drawn later over an earlier one leaves it visible."""
    return [max(1.0, 2.4 - 0.5 * k) for k in range(count)]


def _figure(width: float, height: float) -> Figure:
    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _save(figure: Figure, path: str | Path) -> list[Path]:
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(target, dpi=120)
    return [target]


def fault_changes(run: pd.DataFrame) -> list[tuple[float, tuple[float, ...]]]:
    """(t, W after t) at every step where the true weights ``weight_i`` of ``run`` change."""
    weights = run[list(Columns.of(run).per_thruster("weight"))].to_numpy()
    changed = np.flatnonzero(np.any(np.diff(weights, axis=0) != 0.0, axis=1)) + 1
    t = run["t"].to_numpy()
    return [(float(t[i]), tuple(float(w) for w in weights[i])) for i in changed]


#: Per row of fault-phase labels, the share of the y range added at the top of a labelled axes.
LABEL_HEADROOM = 0.09
#: The axes that got their headroom (weakly held: they go with their figures).
_HEADROOM_GIVEN: weakref.WeakSet[Axes] = weakref.WeakSet()
#: The white ground under a fault phase's label, so the curves it sits on do not hide it.
LABEL_GROUND = {"boxstyle": "square,pad=0.15", "facecolor": "white", "edgecolor": "none", "alpha": 0.85}


def _mark(axes: Axes, phases: list[tuple[float, str]], label: bool) -> None:
    """Each fault phase (start t, text) of ``phases``: a dashed vertical line where a phase begins after
    the first, and with ``label`` the phase's text at the top of the axes, on a white ground so the
    curves under it do not hide it; every other label one line lower, so a short phase's label and
    the next one's do not run into each other. Labelled axes get :data:`LABEL_HEADROOM` more room at
    the top (call it after the curves and the y limits are set), so the labels sit above the curves."""
    siblings = axes.get_shared_y_axes().get_siblings(axes)
    if label and phases and not any(sibling in _HEADROOM_GIVEN for sibling in siblings):
        low, high = axes.get_ylim()
        share = LABEL_HEADROOM * min(len(phases), 2)
        log = axes.get_yscale() == "log" and low > 0.0
        axes.set_ylim(low, high * (high / low) ** share if log else high + share * (high - low))
        _HEADROOM_GIVEN.add(axes)  # once per shared y axis
    for number, (t, text) in enumerate(phases):
        if number:
            axes.axvline(t, color="0.35", lw=0.9, ls="--", zorder=1)
        if label:
            axes.annotate(
                text,
                (t, 1.0),
                xycoords=("data", "axes fraction"),
                xytext=(3, -3 - 10 * (number % 2)),
                textcoords="offset points",
                va="top",
                fontsize=7,
                color="0.2",
                bbox={
                    "boxstyle": "square,pad=0.15",
                    "facecolor": "white",
                    "edgecolor": "none",
                    "alpha": 0.85,
                },
                zorder=6,
            )


def fault_phases(run: pd.DataFrame) -> list[tuple[float, str]]:
    """(start t, "W = diag(...)") of every fault phase of ``run``, the first (from the run's start) too."""
    weights = run[list(Columns.of(run).per_thruster("weight"))].to_numpy()
    starts = [(float(run["t"].iloc[0]), tuple(float(w) for w in weights[0])), *fault_changes(run)]
    return [(t, "W = diag(" + " ".join(f"{w:g}" for w in phase) + ")") for t, phase in starts]


def _mark_faults(axes: Axes, run: pd.DataFrame, label: bool = True) -> None:
    """Every fault phase of ``run`` marked (:func:`fault_phases`); ``label``: with its W written in."""
    _mark(axes, fault_phases(run), label)


def draw_tracking(runs: Runs, title: str = "") -> Figure:
    """Figs. 9 and 12: each run's x-y track, and the desired path drawn on top, thin and dashed."""
    first = next(iter(runs.values()))
    width, height = (float(first[c].max() - first[c].min()) + 1.0 for c in ("x_d", "y_d"))
    figure = _figure(max(6.0, min(12.0, 5.0 * width / height)), 5)
    axes = figure.subplots()
    for (colour, (label, run)), width in zip(_coloured(runs), _widths(len(runs)), strict=True):
        axes.plot(run["x"], run["y"], color=colour, lw=width, label=label)
        axes.plot(run["x"].iloc[0], run["y"].iloc[0], "o", color=colour, ms=4)
    axes.plot(first["x_d"], first["y_d"], color="k", ls="--", lw=0.8, label="desired", zorder=5)
    axes.set(xlabel="x [m]", ylabel="y [m]", title=title or "Tracking", aspect="equal")
    axes.legend(loc="best", fontsize=8)
    return figure


def draw_errors(runs: Runs, title: str = "") -> Figure:
    """Figs. 10 and 13: tracking errors e_x, e_y and e_psi (as the run wraps it, [-pi, pi)) over time."""
    figure = _figure(7, 6.5)
    axes = figure.subplots(3, 1, sharex=True)
    for (colour, (label, run)), width in zip(_coloured(runs), _widths(len(runs)), strict=True):
        values = {"e_x": run["e_x"], "e_y": run["e_y"], "e_psi": run["e_psi"]}
        for ax, column in zip(axes, values, strict=True):
            ax.plot(run["t"], values[column], color=colour, lw=width, label=label)
    first = next(iter(runs.values()))
    for number, (ax, name) in enumerate(zip(axes, ("e_x [m]", "e_y [m]", "e_psi [rad]"), strict=True)):
        _mark_faults(ax, first, label=number == 0)
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
    axes[0].set_title(title or "Tracking errors")
    figure.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=4, fontsize=8)
    axes[-1].set_xlabel("t [s]")
    return figure


def draw_thrusts(runs: Runs, title: str = "") -> Figure:
    """Figs. 11 and 14: the commanded normalised thrust T_i of every thruster over time (limits +-1).

    A run with ``delivered_i`` columns (the thrust the thrusters really produced) also has it drawn,
    dotted. The legend sits below the panels, clear of the curves.
    """
    first = next(iter(runs.values()))
    thrusters = _thruster_ids(first)
    figure = _figure(7, 1.7 * len(thrusters) + 1.3)
    axes = figure.subplots(len(thrusters), 1, sharex=True, squeeze=False)[:, 0]
    for colour, (label, run) in _coloured(runs):
        for ax, i in zip(axes, thrusters, strict=True):
            ax.plot(run["t"], run[f"thrust_{i}"], color=colour, lw=0.9, label=f"{label}: commanded")
            if f"delivered_{i}" in run.columns:
                ax.plot(
                    run["t"], run[f"delivered_{i}"], color=colour, lw=0.9, ls=":", label=f"{label}: delivered"
                )
    for number, (ax, i) in enumerate(zip(axes, thrusters, strict=True)):
        ax.axhline(1.0, color="grey", lw=0.6, ls=":")
        ax.axhline(-1.0, color="grey", lw=0.6, ls=":")
        ax.set_ylim(-1.15, 1.15)
        _mark_faults(ax, first, label=number == 0)
        ax.set_ylabel(f"T{i} ({i}HT)")
    axes[0].set_title(title or "Commanded normalised thruster forces")
    figure.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=3, fontsize=8)
    axes[-1].set_xlabel("t [s]")
    return figure


def draw_comparison(runs: Runs, title: str = "") -> Figure:
    """Fig. 15: controllers compared, x-y tracks and position error |e| over time.

    The track axes span the desired path and the starting points plus :data:`TRACK_MARGIN`; a run that
    leaves them (the paper-gain rbf-nn diverges) is clipped there and its legend entry says so.
    """
    figure = _figure(12, 5)
    track, error = figure.subplots(1, 2)
    first = next(iter(runs.values()))
    starts = {c: [float(run[c].iloc[0]) for run in runs.values()] for c in ("x", "y")}
    box = [
        (
            min(float(first[d].min()), *starts[c]) - TRACK_MARGIN,
            max(float(first[d].max()), *starts[c]) + TRACK_MARGIN,
        )
        for c, d in (("x", "x_d"), ("y", "y_d"))
    ]
    clipped = []
    for colour, (label, run) in _coloured(runs):
        outside = not (run["x"].between(*box[0]).all() and run["y"].between(*box[1]).all())
        clipped += [label] if outside else []
        name = f"{label} (leaves the axes)" if outside else label
        track.plot(run["x"], run["y"], color=colour, lw=1.1, label=name)
        error.semilogy(run["t"], run["e_pos"].clip(lower=1e-6), color=colour, lw=1.1, label=label)
    track.plot(first["x_d"], first["y_d"], color="k", ls="--", lw=0.8, label="desired", zorder=5)
    track.set(xlabel="x [m]", ylabel="y [m]", aspect="equal", xlim=box[0], ylim=box[1])
    heading = title or "Comparison of controllers"
    if clipped:
        heading += f"\n(axes: desired path and starts ± {TRACK_MARGIN:g} m; {', '.join(clipped)} clipped)"
    track.set_title(heading, fontsize=10)
    track.legend(loc="best", fontsize=8)
    error.axhline(0.05, color="grey", lw=0.8, ls=":", label="0.05 m")
    error.set(xlabel="t [s]", ylabel="position error [m]")
    plain_ticks(error.yaxis)
    error.grid(alpha=0.3, which="both")
    error.legend(loc="best", fontsize=8)
    return figure


# -- 6-DOF runs ----------------------------------------------------------------------------------------

#: 6-DOF error panels: (column, axis label, factor to the plotted unit); angles in degrees.
POSE_ERRORS: tuple[tuple[str, str, float], ...] = (
    ("e_x", "e_x [m]", 1.0),
    ("e_y", "e_y [m]", 1.0),
    ("e_z", "e_z [m]", 1.0),
    ("e_phi", "roll e_phi [deg]", 180.0 / np.pi),
    ("e_theta", "pitch e_theta [deg]", 180.0 / np.pi),
    ("e_psi", "yaw e_psi [deg]", 180.0 / np.pi),
)


def _thruster_ids(run: pd.DataFrame) -> list[str]:
    return [str(i + 1) for i in range(Columns.of(run).thrusters)]


def _thruster_grid(figure: Figure, count: int) -> list[Axes]:
    """One panel per thruster, two columns, sharing the time axis and the thrust scale."""
    rows = (count + 1) // 2
    grid = figure.subplots(rows, 2, sharex=True, sharey=True, squeeze=False)
    for extra in grid.ravel()[count:]:
        extra.set_visible(False)
    return list(grid.ravel()[:count])


def run_vehicle(run: pd.DataFrame, vehicle: Vehicle | None = None) -> Vehicle:
    """``vehicle``, or the registered vehicle named by ``run.attrs["vehicle"]`` (pass your own Vehicle)."""
    from plant import vehicles

    return vehicle if vehicle is not None else vehicles.get(str(run.attrs["vehicle"]))


def _thruster_label(vehicle: Vehicle, i: str) -> str:
    names = vehicle.thrusters.names
    j = int(i) - 1
    return f"T{i} ({names[j]})" if j < len(names) else f"T{i}"


def weight_changes(run: pd.DataFrame) -> list[tuple[float, str]]:
    """(t, text) per fault change of ``run``, the text naming only the weights that change: ``w5 1→0``."""
    changes = []
    before = run[list(Columns.of(run).per_thruster("weight"))].to_numpy()[0]
    for time, weights in fault_changes(run):
        moved = [j for j, (old, new) in enumerate(zip(before, weights, strict=True)) if old != new]
        changes.append((time, ", ".join(f"w{j + 1} {before[j]:g}→{weights[j]:g}" for j in moved)))
        before = np.asarray(weights)
    return changes


def weight_phases(run: pd.DataFrame) -> list[tuple[float, str]]:
    """The first phase (``healthy``, or the weights below 1: ``w5 0``) and then :func:`weight_changes`."""
    first = run[list(Columns.of(run).per_thruster("weight"))].to_numpy()[0]
    faulty = [f"w{j + 1} {w:g}" for j, w in enumerate(first) if w != 1.0]
    start = ", ".join(faulty) if faulty else "healthy"
    return [(float(run["t"].iloc[0]), start), *weight_changes(run)]


def _mark_weight_changes(axes: Axes, run: pd.DataFrame, label: bool = True) -> None:
    """Every fault phase of ``run`` marked (:func:`weight_phases`); ``label``: with what changed."""
    _mark(axes, weight_phases(run), label)


def draw_track_views(runs: Runs, title: str = "") -> Figure:
    """The track seen from above (x-y) and from the side (depth z, pointing down, against x or y), each
    run thick to thin with its start marked and the desired path on top, thin and dashed, its end
    marked ``x`` (all there is of a station to hold); and the
    position error ``e_pos`` over time, log scale, where the views cannot show how close a run holds.

    The side view's horizontal axis is the one along which the desired path moves most, and it has the
    same limits as that axis in the top view.
    """
    first = next(iter(runs.values()))
    along = "x" if np.ptp(first["x_d"]) >= np.ptp(first["y_d"]) else "y"
    names = {"x": "x (north) [m]", "y": "y (east) [m]"}
    figure = _figure(13, 4.6)
    top, side, error = figure.subplots(1, 3, width_ratios=(1.0, 1.0, 1.15))
    for (colour, (label, run)), width in zip(_coloured(runs), _widths(len(runs)), strict=True):
        top.plot(run["y"], run["x"], color=colour, lw=width, label=label, zorder=2)
        side.plot(run[along], run["z"], color=colour, lw=width, label=label, zorder=2)
        top.plot(run["y"].iloc[:1], run["x"].iloc[:1], "o", color=colour, ms=5, zorder=3)
        side.plot(run[along].iloc[:1], run["z"].iloc[:1], "o", color=colour, ms=5, zorder=3)
        error.semilogy(run["t"], run["e_pos"].clip(lower=1e-6), color=colour, lw=1.1, label=label)
    for ax, (horizontal, vertical) in ((top, ("y_d", "x_d")), (side, (f"{along}_d", "z_d"))):
        ax.plot(first[horizontal], first[vertical], color="k", ls="--", lw=0.9, label="desired", zorder=5)
        end = (first[horizontal].iloc[-1], first[vertical].iloc[-1])  # a station to hold is a point
        ax.plot(*end, "x", color="k", ms=7, mew=1.5, label="desired at the end", zorder=6)
    top.set(xlabel=names["y"], ylabel=names["x"], title="from above (north up)", aspect="equal")
    side.set(xlabel=names[along], ylabel="z (down) [m]", title="from the side")
    side.set_xlim(top.get_ylim() if along == "x" else top.get_xlim())
    side.invert_yaxis()
    for ax in (top, side):
        ax.grid(alpha=0.3)
        plain_ticks(ax.xaxis)
        plain_ticks(ax.yaxis)
    _mark_weight_changes(error, first)
    error.set(xlabel="t [s]", ylabel="position error |e| [m]", title="position error (below 1 µm: at 1 µm)")
    error.grid(alpha=0.3, which="major")
    plain_ticks(error.yaxis)
    figure.suptitle(title or "Track")
    figure.legend(
        *top.get_legend_handles_labels(), loc="outside lower center", ncols=len(runs) + 1, fontsize=8
    )
    return figure


def draw_pose_errors(runs: Runs, title: str = "") -> Figure:
    """Position errors e_x, e_y, e_z [m] (left) and roll, pitch, yaw errors [deg] (right) over time.

    Angles as the run wraps them ([-pi, pi)); fault changes are marked on every panel.
    """
    figure = _figure(11, 6.5)
    grid = figure.subplots(3, 2, sharex=True, sharey="col")  # metres on the left, degrees on the right
    panels = [*grid[:, 0], *grid[:, 1]]
    for (colour, (label, run)), width in zip(_coloured(runs), _widths(len(runs)), strict=True):
        for ax, (column, _, factor) in zip(panels, POSE_ERRORS, strict=True):
            values = run[column].to_numpy()
            ax.plot(run["t"], factor * values, color=colour, lw=width, label=label)
    first = next(iter(runs.values()))
    for number, (ax, (_, name, _)) in enumerate(zip(panels, POSE_ERRORS, strict=True)):
        _mark_weight_changes(ax, first, label=number in (0, 3))
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        plain_ticks(ax.yaxis)
    grid[0, 0].set_title("Position errors")
    grid[0, 1].set_title("Attitude errors")
    figure.suptitle(title or "Tracking errors")
    figure.legend(*panels[0].get_legend_handles_labels(), loc="outside lower center", ncols=4, fontsize=8)
    for ax in grid[-1]:
        ax.set_xlabel("t [s]")
    return figure


def draw_thrust_bounds(runs: Runs, title: str = "", vehicle: Vehicle | None = None) -> Figure:
    """The commanded normalised thrust of every thruster against its bounds [lower_i, upper_i].

    The bounds are the vehicle's (``vehicle``, default the registered one the runs name,
    :func:`run_vehicle`), drawn as grey lines: for the T200, -4.1 / 5.25 = -0.781 (reverse) and 1.
    """
    first = next(iter(runs.values()))
    ids = _thruster_ids(first)
    made_by = run_vehicle(first, vehicle)
    lower, upper = made_by.bounds
    figure = _figure(11, 1.6 * ((len(ids) + 1) // 2) + 1.3)
    axes = _thruster_grid(figure, len(ids))
    for colour, (label, run) in _coloured(runs):
        for ax, i in zip(axes, ids, strict=True):
            ax.plot(run["t"], run[f"thrust_{i}"], color=colour, lw=0.9, label=f"{label}: commanded")
    margin = 0.1 * float(np.max(upper) - np.min(lower))
    axes[0].set_ylim(float(np.min(lower)) - margin, float(np.max(upper)) + margin)  # shared by every panel
    for number, (ax, i) in enumerate(zip(axes, ids, strict=True)):
        j = int(i) - 1
        ax.axhline(upper[j], color="0.4", lw=0.9, label="bounds [lower, upper]")
        ax.axhline(lower[j], color="0.4", lw=0.9)
        _mark_weight_changes(ax, first, label=number in (0, 1))
        ax.set_ylabel(_thruster_label(made_by, i), fontsize=8)
    figure.suptitle(title or "Commanded thrust and its bounds")
    figure.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=3, fontsize=8)
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    return figure


def draw_delivered(runs: Runs, title: str = "", vehicle: Vehicle | None = None) -> Figure:
    """Per thruster, the commanded thrust (solid) and what the thruster delivered (dashed): lag, rate
    limit, saturation and the true fault weight between them (``vehicle``: as :func:`draw_thrust_bounds`)."""
    first = next(iter(runs.values()))
    made_by = run_vehicle(first, vehicle)
    ids = _thruster_ids(first)
    figure = _figure(11, 1.6 * ((len(ids) + 1) // 2) + 1.3)
    axes = _thruster_grid(figure, len(ids))
    for colour, (label, run) in _coloured(runs):
        for ax, i in zip(axes, ids, strict=True):
            ax.plot(run["t"], run[f"thrust_{i}"], color=colour, lw=0.9, label=f"{label}: commanded")
            ax.plot(
                run["t"], run[f"delivered_{i}"], color=colour, lw=1.1, ls="--", label=f"{label}: delivered"
            )
    for number, (ax, i) in enumerate(zip(axes, ids, strict=True)):
        _mark_weight_changes(ax, first, label=number in (0, 1))
        ax.set_ylabel(_thruster_label(made_by, i), fontsize=8)
        ax.grid(alpha=0.3)
    figure.suptitle(title or "Delivered and commanded thrust")
    figure.legend(*axes[0].get_legend_handles_labels(), loc="outside lower center", ncols=4, fontsize=8)
    for ax in axes[-2:]:
        ax.set_xlabel("t [s]")
    return figure


def _writer(draw: Callable[[Runs, str], Figure]) -> Callable[[Runs, str | Path, str], list[Path]]:
    def plot(runs: Runs, path: str | Path, title: str = "") -> list[Path]:
        return _save(draw(runs, title), path)

    plot.__doc__ = f":func:`{draw.__name__}` written as PNG to ``path``; returns ``[path]``."
    plot.__name__ = draw.__name__.replace("draw_", "plot_")
    return plot


plot_tracking = _writer(draw_tracking)
plot_errors = _writer(draw_errors)
plot_thrusts = _writer(draw_thrusts)
plot_comparison = _writer(draw_comparison)
plot_track_views = _writer(draw_track_views)
plot_pose_errors = _writer(draw_pose_errors)
plot_thrust_bounds = _writer(draw_thrust_bounds)
plot_delivered = _writer(draw_delivered)


@dataclass(frozen=True)
class RunFigure:
    """One figure of a scenario's runs: its file name, title, the function that draws it, and its number
    in the paper (Figs. 9-15; ``None`` beyond the paper). ``by_vehicle``: ``draw`` also takes the
    vehicle (``vehicle=``), for its thrusters' names and bounds."""

    file: str
    title: str
    draw: Callable[..., Figure]
    number: int | None = None
    by_vehicle: bool = False

    def drawn(self, runs: Runs, title: str, vehicle: Vehicle | None = None) -> Figure:
        """``draw(runs, title)``, with ``vehicle=vehicle`` where the figure needs the vehicle."""
        return self.draw(runs, title, vehicle=vehicle) if self.by_vehicle else self.draw(runs, title)


#: Odin's scenarios' figures, numbered as in the paper.
PAPER_FIGURES: dict[str, tuple[RunFigure, ...]] = {
    "circle": (
        RunFigure("fig09_circle_tracking.png", "Circle (Sec. 5.1)", draw_tracking, 9),
        RunFigure("fig10_circle_errors.png", "Circle: tracking errors", draw_errors, 10),
        RunFigure("fig11_circle_thrusts.png", "Circle: commanded normalised thrusts", draw_thrusts, 11),
    ),
    "sinusoid": (
        RunFigure("fig12_sinusoid_tracking.png", "Sinusoid (Sec. 5.2)", draw_tracking, 12),
        RunFigure("fig13_sinusoid_errors.png", "Sinusoid: tracking errors", draw_errors, 13),
        RunFigure("fig14_sinusoid_thrusts.png", "Sinusoid: commanded normalised thrusts", draw_thrusts, 14),
    ),
    "comparison": (RunFigure("fig15_comparison.png", "Sec. 5.3: controllers", draw_comparison, 15),),
}
#: The figures of every 6-DOF scenario, titled after it.
VEHICLE_FIGURES: tuple[RunFigure, ...] = (
    RunFigure("track_views.png", "track from above and the side, position error", draw_track_views),
    RunFigure("pose_errors.png", "position and attitude errors", draw_pose_errors),
    RunFigure("thrust_bounds.png", "commanded thrust and its bounds", draw_thrust_bounds, by_vehicle=True),
    RunFigure("delivered_thrust.png", "delivered and commanded thrust", draw_delivered, by_vehicle=True),
)


def figures_of(scenario: str) -> tuple[tuple[RunFigure, str], ...]:
    """(figure, its title) for ``scenario``: the paper's for Odin's scenarios, :data:`VEHICLE_FIGURES`
    (titled after the scenario) for any other."""
    if scenario in PAPER_FIGURES:
        return tuple((figure, figure.title) for figure in PAPER_FIGURES[scenario])
    return tuple((figure, f"{scenario}: {figure.title}") for figure in VEHICLE_FIGURES)


def scenario_figures(
    scenario: str, runs: Runs, directory: str | Path, vehicle: Vehicle | None = None
) -> list[Path]:
    """The figures of one scenario (:func:`figures_of`) drawn from ``runs`` into ``directory``.

    ``vehicle``: the runs' vehicle, needed where it is not registered (default: the registered vehicle
    the runs name, :func:`run_vehicle`).
    """
    out = Path(directory)
    return [
        path
        for figure, title in figures_of(scenario)
        for path in _save(figure.drawn(runs, title, vehicle), out / figure.file)
    ]


def paper_figures(circle: Runs, sinusoid: Runs, comparison: Runs, directory: str | Path) -> list[Path]:
    """Figs. 9-15 as ``fig09_circle_tracking.png`` ... ``fig15_comparison.png`` in ``directory``."""
    runs = {"circle": circle, "sinusoid": sinusoid, "comparison": comparison}
    return [path for scenario, group in runs.items() for path in scenario_figures(scenario, group, directory)]
