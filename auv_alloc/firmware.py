"""What your firmware loses: ArduSub's and PX4's mixers against the exact allocator on one vehicle.

``compare(name)`` draws demands, allocates them with every mixer, and scores each against the attainable
set (the exact gauge t*, :func:`allocators.attainable`; t* <= 1 means a demand can be met):

* ``met``: the share of the attainable demands the mixer meets (max_j |achieved_j - tau_j| <= 1e-6);
* ``turn_median``, ``turn_p95``, ``turn_max`` [deg]: the angle between achieved and demand over the demands
  the mixer does not meet (all of them, attainable or not), in normalised demand units (Eq. 12's scaling);
* ``delivered``: the median of (achieved . tau) / |tau|^2, the share of the demand's magnitude delivered
  along its direction; ``of_best`` the median of that share divided by the most any allocator can deliver
  along it, min(1, 1 / t*).

Demands: ``count`` directions drawn uniformly on the unit sphere of the demand space (normal deviates,
normalised), each scaled to s times the attainable boundary along it, tau = s d / t*(d), s ~ U(0.2, 3)
(so 29 % of them are attainable in expectation); seeded by ``seed``. :func:`figure` draws slices of the
attainable set with each mixer's reachable set overlaid.

Vehicles (:func:`layout`): the project's vehicles (``plant.vehicles``; the BlueROV2 Heavy is mixed with
ArduSub's vectored-6DOF table, whose motor order and directions it shares) and ArduSub's built-in frames
as ``ardusub-<frame>`` with the effectiveness their tables imply (``plant.frames.from_ardusub``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

import allocators
from plant import frames, vehicle_file, vehicles

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

#: The allocators a comparison runs: the two firmwares' mixers, PX4's with desaturation, and two of ours.
MIXERS: tuple[str, ...] = ("ardusub", "px4", "px4-desaturate", "scale", "linf")
#: A demand counts as met within this (normalised units, the allocators' default tolerance).
MET_TOL = 1e-6
#: Demands are drawn at s times the attainable boundary, s uniform in this range.
SCALES = (0.2, 3.0)


@dataclass(frozen=True, eq=False)
class FirmwareLayout:
    """A vehicle as the comparison needs it: B, bounds, and the ArduSub factor table and rule for it.

    ``factors`` is ``None`` where ArduSub has no table for the vehicle (one is then derived from B,
    ``allocators.ardusub.derived_factors``).
    """

    name: str
    effectiveness: np.ndarray = field(repr=False)
    bounds: tuple[np.ndarray, np.ndarray] = field(repr=False)
    axes: tuple[str, ...]
    factors: np.ndarray | None = field(repr=False, default=None)
    mixing: str = "auto"
    description: str = ""

    def options(self, name: str) -> dict[str, Any]:
        """``allocators.create`` options of allocator ``name`` on this layout."""
        options: dict[str, Any] = {"bounds": self.bounds}
        if name == "ardusub":
            options.update(factors=self.factors, mixing=self.mixing, axes=self.axes or None)
        return options

    def create(self, name: str) -> allocators.Allocator:
        """The allocator ``name`` built for this layout."""
        return allocators.create(name, self.effectiveness, **self.options(name))


def names() -> list[str]:
    """Every layout name :func:`layout` knows."""
    return [*vehicles.names(), *(f"ardusub-{frame}" for frame in frames.ARDUSUB_FRAMES)]


def layout(name: str) -> FirmwareLayout:
    """The layout called ``name`` (see :func:`names`), or of the vehicle file ``name`` (:func:`described`).

    Raises
    ------
    VehicleFileError
        For a name that is neither known nor a readable vehicle file; the message lists the known names.
    """
    if name.startswith("ardusub-") and name.removeprefix("ardusub-") in frames.ARDUSUB_FRAMES:
        frame = frames.from_ardusub(name.removeprefix("ardusub-"))
        return FirmwareLayout(
            name, frame.effectiveness, frame.bounds, frame.axes, frame.axis_factors, frame.mixing,
            f"ArduSub frame {frame.name}: the effectiveness its factor table implies",
        )  # fmt: skip
    if name not in vehicles.names():
        return described(vehicle_file.resolve(name))  # a file; VehicleFileError naming the valid names
    vehicle = vehicles.get(name)
    if name == "bluerov2-heavy":  # ArduSub's vectored-6DOF motor order and directions (its docstring)
        frame = frames.from_ardusub("vectored-6dof")
        return FirmwareLayout(
            name, vehicle.effectiveness, vehicle.bounds, vehicle.axes, frame.axis_factors, frame.mixing,
            "BlueROV2 Heavy geometry, mixed with ArduSub's vectored-6DOF table",
        )  # fmt: skip
    return FirmwareLayout(
        name, vehicle.effectiveness, vehicle.bounds, vehicle.axes, None, "auto",
        f"{name} geometry, ArduSub table derived from B",
    )  # fmt: skip


def described(vehicle: vehicle_file.VehicleDescription) -> FirmwareLayout:
    """The layout of a vehicle read from a file (``plant.vehicle_file``): its B and bounds, and its ArduSub
    table if the file gives one (else one is derived from B)."""
    frame = vehicle.frame
    return FirmwareLayout(
        vehicle.name, vehicle.effectiveness, vehicle.bounds, vehicle.axes,
        None if frame is None else frame.axis_factors, "auto" if frame is None else frame.mixing,
        f"{vehicle.name} ({vehicle.source})" + (", ArduSub table derived from B" if frame is None else ""),
    )  # fmt: skip


def draw_demands(
    gauge: allocators.Attainable, count: int, seed: int, scales: tuple[float, float] = SCALES
) -> np.ndarray:
    """(count, k) demands tau = s d / t*(d): uniform directions d, s ~ U(scales) (module docstring)."""
    rng = np.random.default_rng(seed)
    k = gauge.effectiveness.shape[0]
    directions = rng.normal(size=(count, k))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    boundary = np.asarray(gauge.gauge(directions), dtype=float)
    return directions * (rng.uniform(*scales, size=count) / boundary)[:, None]


@dataclass(frozen=True)
class Comparison:
    """The scores of :func:`compare`: one row per allocator in ``table``, and what was drawn."""

    vehicle: str
    count: int
    seed: int
    attainable: int
    table: pd.DataFrame

    def describe(self) -> str:
        """How the demands were drawn, in one sentence (the CLI prints it above the table)."""
        low, high = SCALES
        return (
            f"{self.vehicle}: {self.count} demands on uniform random directions at {low:g}-{high:g}x the "
            f"attainable boundary (uniform factor, seed {self.seed}); {self.attainable} attainable"
        )


def angles(achieved: np.ndarray, demands: np.ndarray) -> np.ndarray:
    """The angle [deg] between each row of achieved and of demands: 2 atan2(|a - d|, |a + d|) of the unit
    vectors (accurate near 0, unlike arccos of the cosine); 90 where achieved is zero."""
    norms = np.linalg.norm(achieved, axis=1, keepdims=True)
    a = np.divide(achieved, norms, out=np.zeros_like(achieved), where=norms > 0.0)
    d = demands / np.linalg.norm(demands, axis=1, keepdims=True)
    angle = 2.0 * np.arctan2(np.linalg.norm(a - d, axis=1), np.linalg.norm(a + d, axis=1))
    return np.where(norms[:, 0] > 0.0, np.degrees(angle), 90.0)


def score(achieved: np.ndarray, demands: np.ndarray, optimum: np.ndarray) -> dict[str, float]:
    """The module docstring's scores of one allocator's ``achieved`` (N, k) for ``demands`` with t* (N,)."""
    missed = np.abs(achieved - demands).max(axis=1) > MET_TOL
    attainable = optimum <= 1.0
    turn = angles(achieved[missed], demands[missed])
    delivered = np.einsum("nk,nk->n", achieved, demands) / np.einsum("nk,nk->n", demands, demands)
    best = np.minimum(1.0, 1.0 / optimum)

    def quantile(values: np.ndarray, q: float) -> float:
        return float(np.quantile(values, q)) if values.size else 0.0

    return {
        "met": float(np.mean(~missed[attainable])) if attainable.any() else float("nan"),
        "turn_median": quantile(turn, 0.5),
        "turn_p95": quantile(turn, 0.95),
        "turn_max": float(turn.max(initial=0.0)),
        "delivered": float(np.median(delivered)),
        "of_best": float(np.median(delivered / best)),
    }


def compare(
    vehicle: str | FirmwareLayout, count: int = 20_000, seed: int = 0, mixers: tuple[str, ...] = MIXERS
) -> Comparison:
    """Score every mixer of ``mixers`` on ``vehicle``'s demands (module docstring).

    Parameters
    ----------
    vehicle : str or FirmwareLayout
        A name of :func:`names` or a layout.
    count : int
        How many demands to draw (at least 1).
    seed : int
        The seed of the demands.
    mixers : tuple of str
        Registered allocator names.
    """
    import pandas as pd

    if count < 1:
        raise ValueError(f"count must be at least 1, got {count}")
    spec = vehicle if isinstance(vehicle, FirmwareLayout) else layout(vehicle)
    gauge = allocators.attainable(spec.effectiveness, bounds=spec.bounds)
    demands = draw_demands(gauge, count, seed)
    optimum = np.asarray(gauge.gauge(demands), dtype=float)
    rows = []
    for name in mixers:
        batch = spec.create(name).allocate_many(demands)
        rows.append({"allocator": name, **score(batch.achieved, demands, optimum)})
    table = pd.DataFrame(rows).set_index("allocator")
    return Comparison(spec.name, count, seed, int(np.sum(optimum <= 1.0)), table)


#: The pairs of axes :func:`figure` slices a 6-DOF set along (surge-sway, surge-heave, heave-yaw).
SLICES_6DOF = (("X", "Y"), ("X", "Z"), ("Z", "N"))


def slice_boundaries(
    spec: FirmwareLayout,
    plane: tuple[int, int],
    mixers: tuple[str, ...],
    points: int = 361,
    reach: float = 3.0,
    gauge: allocators.Attainable | None = None,
) -> dict[str, np.ndarray]:
    """Per curve, (points, 2) coordinates in the plane of rows ``plane``: ``attainable`` is the slice's
    boundary (d / t*(d) for unit d in the plane); each mixer's is its achieved force, projected on the
    plane, for demands ``reach`` times beyond that boundary (where it saturates: its reachable set).
    ``gauge`` is ``spec``'s attainable set when the caller has built it already."""
    k = spec.effectiveness.shape[0]
    theta = np.linspace(0.0, 2.0 * np.pi, points)
    directions = np.zeros((points, k))
    directions[:, plane[0]], directions[:, plane[1]] = np.cos(theta), np.sin(theta)
    gauge = gauge or allocators.attainable(spec.effectiveness, bounds=spec.bounds)
    boundary = directions / np.asarray(gauge.gauge(directions), dtype=float)[:, None]
    curves = {"attainable": boundary[:, list(plane)]}
    for name in mixers:
        achieved = spec.create(name).allocate_many(reach * boundary).achieved
        curves[name] = achieved[:, list(plane)]
    return curves


def attainable_demands(gauge: allocators.Attainable, count: int = 20_000, seed: int = 0) -> np.ndarray:
    """The demands of :func:`draw_demands` (``count``, ``seed``) that are attainable (t* <= 1)."""
    demands = draw_demands(gauge, count, seed)
    return demands[np.asarray(gauge.gauge(demands), dtype=float) <= 1.0]


def attainable_turns(spec: FirmwareLayout, mixer: str, demands: np.ndarray) -> np.ndarray:
    """The turn [deg] of each of the attainable ``demands`` (:func:`attainable_demands`) under ``mixer``:
    0 where it is met (within MET_TOL), else the angle between achieved and demanded."""
    achieved = spec.create(mixer).allocate_many(demands).achieved
    missed = np.abs(achieved - demands).max(axis=1) > MET_TOL
    return np.where(missed, angles(achieved, demands), 0.0)


def figure(
    vehicle: str | FirmwareLayout, mixers: tuple[str, ...] = MIXERS, count: int = 20_000, seed: int = 0
) -> Figure:
    """Slices of the attainable set (grey) with each mixer's reachable set overlaid, and a last panel with
    the share of attainable demands each mixer turns by at most a given angle (matplotlib Figure).

    6-DOF layouts are cut along :data:`SLICES_6DOF`; others along their first axis pairs. A mixer can
    reach all of every two-axis slice and still lose demands that mix three or more axes (on ArduSub's
    vectored-6DOF frame every mixer covers each of the 15 axis-pair slices, yet meets 82 % of the
    attainable demands): the last panel, over :func:`draw_demands` (``count``, ``seed``), shows those.
    """
    from matplotlib.figure import Figure

    from benchmarks.styles import style

    spec = vehicle if isinstance(vehicle, FirmwareLayout) else layout(vehicle)
    axes = spec.axes or tuple(f"tau{j}" for j in range(spec.effectiveness.shape[0]))
    pairs = [p for p in SLICES_6DOF if set(p) <= set(axes)] or [(axes[0], axes[j]) for j in (1, 2)][
        : len(axes) - 1
    ]
    gauge = allocators.attainable(spec.effectiveness, bounds=spec.bounds)
    fig = Figure(figsize=(4.2 * (len(pairs) + 1), 4.2), layout="constrained")
    *slices, turns = fig.subplots(1, len(pairs) + 1, squeeze=False)[0]
    for panel, (first, second) in zip(slices, pairs, strict=True):
        curves = slice_boundaries(spec, (axes.index(first), axes.index(second)), mixers, gauge=gauge)
        attainable = curves.pop("attainable")
        panel.fill(*attainable.T, color="0.85", label="attainable (exact)")
        for spare, (name, curve) in enumerate(curves.items()):
            panel.plot(*curve.T, color=style(name, spare).colour, lw=1.2, label=name)
        panel.set(xlabel=f"{first} (normalised)", ylabel=f"{second} (normalised)", aspect="equal")
        panel.set_title(f"{first}-{second} slice", fontsize=10)
    slices[0].legend(fontsize=7, loc="lower left")
    lowest, widest = 1.0, 1.0
    demands = attainable_demands(gauge, count, seed)
    for spare, name in enumerate(mixers):
        turn = np.sort(attainable_turns(spec, name, demands))
        share = np.arange(1, turn.size + 1) / max(turn.size, 1)
        lowest, widest = min(lowest, float(np.mean(turn == 0.0))), max(widest, float(turn.max(initial=0)))
        turns.step(
            np.r_[0.0, turn],
            np.r_[0.0, share],
            where="post",
            color=style(name, spare).colour,
            lw=1.2,
            label=name,
        )
    turns.set(  # the met share sits at 0 degrees; an exact method is the vertical line there
        xlabel="turn of the delivered force [deg]",
        ylabel="share of attainable demands",
        xlim=(-0.02 * widest, 1.05 * widest),
        ylim=(max(0.0, lowest - 0.05), 1.01),
    )
    turns.set_title("attainable demands turned by at most", fontsize=10)
    turns.legend(fontsize=7, loc="lower right")
    fig.suptitle(
        f"{spec.name}: reachable sets at 3x the boundary, projected on each slice; "
        f"turns of {count} random demands (seed {seed})",
        fontsize=10,
    )
    return fig
