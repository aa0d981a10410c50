"""Benchmark figures (matplotlib's Agg canvas, no pyplot: no global state, no display needed).

Each figure has a ``draw_*`` function that returns the :class:`~matplotlib.figure.Figure` and a
function that writes it as PNG and returns the path:

* :func:`draw_runtime` / :func:`runtime_distribution`: CPU time per call per allocator, log scale,
  boxes coloured by allocator family.
* :func:`draw_error_vs_runtime` / :func:`error_vs_runtime`: magnitude error against CPU time per call,
  one point per (allocator, case), one panel per family.
* :func:`draw_attainable_slice` / :func:`attainable_slice`: a plane through the demand space (for Odin,
  tau_N = 0) with the boundary of the attainable set, ||T*||_inf = 1 (Eq. 21), and where each
  allocator lands for demands beyond it, one panel per family.

Every allocator is drawn in its style of :mod:`benchmarks.styles` (filled markers: exact methods);
panels that compare share their axes, and tick labels are plain numbers.
Only a method's own answers are drawn: a row that raised or that the safety net answered (``rescue``
other than ``none``) is the method's failure, counted in the summary, not a point of its scatter.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

try:
    from matplotlib.axes import Axes
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch
    from matplotlib.ticker import FuncFormatter
except ImportError as exc:  # matplotlib is the optional 'plots' extra
    raise ImportError(
        "the benchmark figures need matplotlib, the optional 'plots' extra: "
        "pip install 'auv-allocation[plots]'"
    ) from exc

import allocators
from allocators.exact import attainable
from benchmarks.styles import (
    FAMILY_COLOURS,
    LEGEND_TITLE,
    by_family,
    family_of,
    style,
)
from closedloop.plots import plain_number, plain_ticks

PathLike = str | os.PathLike[str]
#: Thrust bounds (lower, upper), each a number or one per thruster.
Bounds = tuple[float | Sequence[float], float | Sequence[float]]
#: Axis labels of Odin's normalised demand (Eq. 12): surge force, sway force, yaw moment.
ODIN_DOFS: tuple[str, ...] = ("tau_X", "tau_Y", "tau_N")


def _blank(width: float, height: float) -> Figure:
    figure = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _figure(width: float, height: float) -> tuple[Figure, Axes]:
    figure = _blank(width, height)
    return figure, figure.subplots()


def _save(figure: Figure, path: PathLike) -> Path:
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(target, dpi=120, bbox_inches="tight")
    return target


def _ran(results: pd.DataFrame) -> pd.DataFrame:
    """The rows the method answered itself: it did not raise and the safety net did not answer."""
    return results[(results["error"] == "") & (results["rescue"] == allocators.Rescue.NONE.label)]


def _styles(names: Sequence[str]) -> dict[str, dict[str, Any]]:
    """name -> scatter keywords, unknown names taking the spare markers in turn."""
    spare = iter(range(len(names)))
    return {name: style(name, next(spare)).scatter() for name in names}


def _family_panels(figure: Figure, families: Sequence[str]) -> list[Axes]:
    """One panel per family, two columns, sharing both axes (so the panels compare at a glance)."""
    columns = 1 if len(families) == 1 else 2
    rows = (len(families) + columns - 1) // columns
    grid = figure.subplots(rows, columns, sharex=True, sharey=True, squeeze=False)
    for extra in grid.ravel()[len(families) :]:
        extra.set_visible(False)
    for axes, family in zip(grid.ravel(), families, strict=False):
        axes.set_title(family)
    return list(grid.ravel()[: len(families)])


def _label_outer(panels: Sequence[Axes], xlabel: str, ylabel: str) -> None:
    """``xlabel`` under the lowest panel of each column, ``ylabel`` left of the first column's panels."""
    columns = 1 if len(panels) == 1 else 2
    for index, axes in enumerate(panels):
        if index + columns >= len(panels):
            axes.set_xlabel(xlabel)
        if index % columns == 0:
            axes.set_ylabel(ylabel)


#: The runtime boxes' whiskers [percentiles]: a loaded machine's rare slow calls stay out of the scale.
WHISKERS = (5.0, 95.0)


def draw_runtime(results: pd.DataFrame) -> Figure:
    """Box plot of ``cpu_time`` [µs] per allocator that ran, grouped and coloured by family, log scale.

    The CPU time of each call (:mod:`benchmarks.runner`: the process's CPU clock around ``allocate``),
    not its wall-clock time: on a shared machine a call that waits for a core takes longer on the wall
    but not on the CPU, so the boxes show the method's cost, not the machine's load. Boxes span the
    quartiles, whiskers :data:`WHISKERS`; the calls beyond them are not drawn, so they do not set the
    scale.
    """
    ran = _ran(results)
    groups = by_family(list(dict.fromkeys(ran["allocator"])))
    names = [name for members in groups.values() for name in members]
    figure, axes = _figure(max(4.0, 0.55 * len(names) + 2.0), 4.0)
    boxes = axes.boxplot(
        [1e6 * ran.loc[ran["allocator"] == name, "cpu_time"] for name in names],
        whis=WHISKERS,
        showfliers=False,
        patch_artist=True,
        widths=0.6,
        medianprops={"color": "white", "linewidth": 1.5},
    )
    for box, name in zip(boxes["boxes"], names, strict=True):
        box.set(facecolor=FAMILY_COLOURS[family_of(name)], edgecolor="0.2", alpha=0.85)
    axes.set_xticks(range(1, len(names) + 1), names, rotation=35, ha="right")
    axes.set_yscale("log")
    axes.set_ylabel("CPU time per call [µs]")
    axes.set_title("CPU time per allocate() call (boxes: quartiles, whiskers: 5-95 %, white: median)")
    axes.grid(True, axis="y", which="major", alpha=0.3)
    plain_ticks(axes.yaxis)
    handles = [Patch(color=FAMILY_COLOURS[family], label=family) for family in groups]
    axes.legend(handles=handles, fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return figure


def runtime_distribution(results: pd.DataFrame, path: PathLike) -> Path:
    """:func:`draw_runtime` written to ``path``."""
    return _save(draw_runtime(results), path)


def draw_error_vs_runtime(results: pd.DataFrame) -> Figure:
    """Magnitude error |tau - achieved| / |tau| against the call's CPU time (as :func:`draw_runtime`), one
    point per (allocator, case).

    One panel per allocator family (:func:`benchmarks.styles.by_family`), all panels on the same axes,
    so a family's members are told apart by colour and marker and the families compare panel to panel.
    """
    ran = _ran(results)
    names = list(dict.fromkeys(ran["allocator"]))
    groups = by_family(names)
    figure = _blank(10.0, 3.4 * ((len(groups) + 1) // 2) + 0.6)
    panels = _family_panels(figure, list(groups))
    styles = _styles(names)
    for axes, members in zip(panels, groups.values(), strict=True):
        for name in members:
            rows = ran[ran["allocator"] == name]
            axes.scatter(
                1e6 * rows["cpu_time"], rows["magnitude_error"], s=12, alpha=0.5, label=name, **styles[name]
            )
        axes.set_xscale("log")
        axes.set_yscale("symlog", linthresh=1e-6)
        axes.grid(True, alpha=0.3)
        axes.legend(fontsize="small", markerscale=1.5, loc="center right", ncols=2)
    panels[0].set_ylim(bottom=0.0)
    for axes in panels:
        plain_ticks(axes.xaxis)
        axes.yaxis.set_major_formatter(FuncFormatter(plain_number))
    _label_outer(panels, "CPU time per call [µs]", "|tau - achieved| / |tau|")
    figure.suptitle(f"Error against runtime, one point per case ({LEGEND_TITLE})")
    return figure


def error_vs_runtime(results: pd.DataFrame, path: PathLike) -> Path:
    """:func:`draw_error_vs_runtime` written to ``path``."""
    return _save(draw_error_vs_runtime(results), path)


#: The attainable slice's marker areas [pt^2]: the last member of a family drawn smallest, the first largest.
SLICE_MARKER = (30.0, 190.0)


def draw_attainable_slice(
    allocator_names: Sequence[str],
    *,
    weights: Sequence[float],
    effectiveness: np.ndarray | None = None,
    bounds: Bounds | None = None,
    plane: tuple[int, int] = (0, 1),
    demands: int = 8,
    beyond: float = 1.2,
    labels: Sequence[str] = ODIN_DOFS,
) -> Figure:
    """The slice of demand space spanned by DOFs ``plane`` (the others 0) under ``weights``.

    The attainable set is {tau : t*(tau) <= 1} and t* is positively homogeneous, so along a unit
    direction u its boundary lies at radius 1 / t*(u): the curve is exact, no contouring needed. The
    ``demands`` test demands sit ``beyond`` times outside it; each allocator's achieved tau is drawn
    projected onto the plane (an allocator that turns the direction also leaves the plane). One panel
    per allocator family, on the same axes, each with the boundary and the demands; a family's members
    are drawn from large to small markers (:data:`SLICE_MARKER`), so coinciding answers all show.
    ``bounds`` (lower,
    upper) are the thrusters' (default the allocators', [-1, 1]): the set and every allocator use them.
    Allocators that cannot be built are left out.
    """
    b = allocators.ODIN_EFFECTIVENESS if effectiveness is None else np.asarray(effectiveness, dtype=float)
    w = np.asarray(weights, dtype=float)
    i, j = plane

    def in_plane(angle: np.ndarray) -> np.ndarray:
        points = np.zeros((angle.size, b.shape[0]))
        points[:, i], points[:, j] = np.cos(angle), np.sin(angle)
        return points

    circle = in_plane(np.linspace(0.0, 2.0 * np.pi, 361))
    zonotope = attainable(b, w, bounds)
    limits = {} if bounds is None else {"bounds": bounds}
    boundary = circle / np.asarray(zonotope.gauge(circle))[:, None]
    tests = in_plane(np.linspace(0.0, 2.0 * np.pi, demands, endpoint=False) + np.pi / demands)
    tests *= beyond / np.asarray(zonotope.gauge(tests))[:, None]

    achieved: dict[str, np.ndarray] = {}
    for name in allocator_names:
        try:
            batch = allocators.create(name, b, **limits).allocate_many(tests, w)
        except (ImportError, allocators.AllocationInputError):
            continue
        achieved[name] = batch.achieved[~batch.rescued]  # the safety net's answers are not the method's
    groups = by_family(list(achieved)) or {"": []}
    figure = _blank(9.0, 4.2 * ((len(groups) + 1) // 2) + 0.6)
    panels = _family_panels(figure, list(groups))
    styles = _styles(list(achieved))
    for axes, members in zip(panels, groups.values(), strict=True):
        axes.fill(boundary[:, i], boundary[:, j], color="0.92", zorder=0)
        axes.plot(boundary[:, i], boundary[:, j], color="k", lw=1.5, label="attainable boundary (t* = 1)")
        axes.scatter(
            tests[:, i], tests[:, j], marker="x", color="k", s=40, label=f"demand ({beyond:g}x beyond)"
        )
        # where members answer alike their points coincide: each drawn smaller than the one before,
        # so every member's marker still shows as a ring around the next
        sizes = np.linspace(SLICE_MARKER[1], SLICE_MARKER[0], len(members)) if len(members) > 1 else [40.0]
        for name, size in zip(members, sizes, strict=True):
            axes.scatter(achieved[name][:, i], achieved[name][:, j], s=size, label=name, **styles[name])
        axes.set_aspect("equal")
        axes.grid(True, alpha=0.3)
        axes.legend(fontsize="x-small", loc="center", framealpha=0.9)
        plain_ticks(axes.xaxis)
        plain_ticks(axes.yaxis)
    _label_outer(panels, labels[i], labels[j])
    fault = " ".join(f"{x:g}" for x in w)
    figure.suptitle(f"Attainable set, slice {labels[i]}-{labels[j]}, W = diag({fault}) ({LEGEND_TITLE})")
    return figure


def attainable_slice(
    allocator_names: Sequence[str],
    path: PathLike,
    *,
    weights: Sequence[float],
    effectiveness: np.ndarray | None = None,
    bounds: Bounds | None = None,
    plane: tuple[int, int] = (0, 1),
    demands: int = 8,
    beyond: float = 1.2,
    labels: Sequence[str] = ODIN_DOFS,
) -> Path:
    """:func:`draw_attainable_slice` written to ``path``."""
    figure = draw_attainable_slice(
        allocator_names,
        weights=weights,
        effectiveness=effectiveness,
        bounds=bounds,
        plane=plane,
        demands=demands,
        beyond=beyond,
        labels=labels,
    )
    return _save(figure, path)


def plot_all(
    results: pd.DataFrame,
    folder: PathLike,
    *,
    slice_weights: Sequence[float],
    effectiveness: np.ndarray | None = None,
    bounds: Bounds | None = None,
    labels: Sequence[str] = ODIN_DOFS,
) -> list[Path]:
    """The three figures of a sweep on one layout into ``folder`` (default Odin's; else its
    ``effectiveness``, ``bounds`` and DOF ``labels``); the slice, through the first two DOFs, uses
    ``slice_weights``."""
    target = Path(folder)
    names = list(dict.fromkeys(_ran(results)["allocator"]))
    return [
        runtime_distribution(results, target / "runtime.png"),
        error_vs_runtime(results, target / "error_vs_runtime.png"),
        attainable_slice(
            names,
            target / "attainable_slice.png",
            weights=slice_weights,
            effectiveness=effectiveness,
            bounds=bounds,
            labels=labels,
        ),
    ]
