"""What an allocation returns: :class:`Allocation`, :class:`AllocationBatch` and the :class:`Outcome` enum.

Results are values. Code reads ``outcome``, ``rescue``, ``rank_deficient``, ``fallback`` and ``stage``;
``status`` is display text derived from them and is never parsed. ``rescue`` (a :class:`Rescue`) says
whether the safety net (:mod:`allocators.guard`) answered in the method's place, and why: a benchmark
counts such an answer as the method's failure, whatever its ``outcome``.

:class:`Solution` and :class:`BatchSolution` are what a method hands its plan before that bookkeeping.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from functools import cached_property
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:  # pandas is imported only by to_frame(), so `import allocators` stays light
    import pandas as pd


#: A thrust within SATURATION_TOL of a bound counts as saturated.
SATURATION_TOL = 1e-9


def saturated(thrust: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Which thrusts sit within :data:`SATURATION_TOL` of a bound (elementwise)."""
    return (thrust >= upper - SATURATION_TOL) | (thrust <= lower + SATURATION_TOL)


class Outcome(IntEnum):
    """How an allocator arrived at its thrust (stored as a small integer code in batches)."""

    #: The exact optimum of the method's problem, demand met (linf, the LPs, the QPs).
    OPTIMAL = 0
    #: A linear map (pseudo-inverse family) whose answer already lies within the bounds.
    UNSATURATED = 1
    #: T-approximation: the map's answer clipped to the bounds (Sec. 4.2.2).
    TRUNCATED = 2
    #: S-approximation: the map's answer divided by its utilisation (Sec. 4.2.2).
    SCALED = 3
    #: Outside the attainable set: the largest attainable multiple of the demand, T* / t*.
    DIRECTION_PRESERVED = 4
    #: The demand cannot be met; the answer minimises a residual (the QP's slack, or an LP in a box).
    LEAST_RESIDUAL = 5
    #: QPSO's best point found within the bounds: a heuristic, not a certified optimum.
    BEST_FOUND = 6
    #: QPSO's literal penalty search (``parametrisation="penalty"``): the equality is only approached.
    PENALTY = 7
    #: Every thruster is dead: zero thrust.
    NO_THRUST = 8
    #: A firmware mixer's thruster groups each divided by their utilisation (ArduSub's vectored-6DOF).
    GROUP_SCALED = 9
    #: PX4's sequential desaturation moved the thrust along the mix columns of low-priority axes.
    DESATURATED = 10

    def __str__(self) -> str:  # Python 3.11's IntEnum prints the bare number; print(outcome) names it
        return f"{type(self).__name__}.{self.name}"

    @property
    def label(self) -> str:
        """The display word, e.g. ``direction-preserved``."""
        return self.name.lower().replace("_", "-")


class Rescue(IntEnum):
    """Whether the safety net (:mod:`allocators.guard`) answered in the method's place, and why.

    Anything but ``NONE`` means the thrust is the exact fallback's (or, if that failed too, the dead
    thrust), not the method's: the method failed on this call.
    """

    #: The method answered itself.
    NONE = 0
    #: The method's thrust held NaN or infinity.
    NON_FINITE = 1
    #: The method's thrust left its bounds (static or per call) by more than round-off.
    OUT_OF_BOUNDS = 2
    #: The method raised an exception.
    RAISED = 3
    #: The method's own solver gave up (a status other than solved) and it handed the call over.
    SOLVER_FAILED = 4

    @property
    def label(self) -> str:
        """The display words, e.g. ``out-of-bounds``."""
        return self.name.lower().replace("_", "-")


class Solution(NamedTuple):
    """What a method hands back to its plan before the shared bookkeeping."""

    thrust: np.ndarray
    outcome: Outcome
    iterations: int = 0
    fallback: str | None = None
    stage: str | None = None
    rescue: Rescue = Rescue.NONE


class BatchSolution(NamedTuple):
    """N solutions: thrust (N, m), outcome and rescue codes (N,), iterations (N,), fallback and stage (N,)."""

    thrust: np.ndarray
    outcome: np.ndarray
    iterations: np.ndarray
    fallback: np.ndarray
    stage: np.ndarray
    rescue: np.ndarray

    @classmethod
    def uniform(
        cls, thrust: np.ndarray, outcome: np.ndarray | Outcome, stage: str | None = None
    ) -> BatchSolution:
        """A batch with no iterations, fallbacks or rescues; ``outcome`` one code or one per row."""
        rows = thrust.shape[0]
        codes = np.broadcast_to(np.asarray(outcome, dtype=np.int8), (rows,)).copy()
        return cls(
            thrust,
            codes,
            np.zeros(rows, dtype=int),
            np.full(rows, None, dtype=object),
            np.full(rows, stage),
            np.zeros(rows, dtype=np.int8),
        )

    @classmethod
    def stack(cls, solutions: list[Solution], thrusters: int) -> BatchSolution:
        return cls(
            thrust=np.array([s.thrust for s in solutions], dtype=float).reshape(len(solutions), thrusters),
            outcome=np.array([s.outcome for s in solutions], dtype=np.int8),
            iterations=np.array([s.iterations for s in solutions], dtype=int),
            fallback=np.array([s.fallback for s in solutions] + [None], dtype=object)[:-1],
            stage=np.array([s.stage for s in solutions] + [None], dtype=object)[:-1],
            rescue=np.array([s.rescue for s in solutions], dtype=np.int8),
        )

    def row(self, index: int) -> Solution:
        """Row ``index`` as a :class:`Solution`."""
        return Solution(
            self.thrust[index],
            Outcome(int(self.outcome[index])),
            int(self.iterations[index]),
            self.fallback[index],
            self.stage[index],
            Rescue(int(self.rescue[index])),
        )


def status_text(
    outcome: Outcome,
    rank_deficient: bool,
    fallback: str | None = None,
    stage: str | None = None,
    feasible: bool = True,
    rescue: Rescue = Rescue.NONE,
) -> str:
    """The one place that turns the structured fields into display text.

    An answer the method calls ``unsaturated`` or ``optimal`` that still misses the demand (Eq. 17 as
    printed solves B T = tau, not B W T = tau; a rank-deficient B W meets only the controllable part)
    says ``demand not met``.
    """
    text = outcome.label
    if not feasible and outcome in (Outcome.UNSATURATED, Outcome.OPTIMAL):
        text = f"{text}, demand not met"
    if stage:
        text = f"{stage}: {text}"
    if rank_deficient:
        text = f"rank-deficient, {text}"
    if rescue is not Rescue.NONE:
        text = f"safety net ({rescue.label}): {text}"
    if fallback:
        text = f"{text} (fell back: {fallback})"
    return text


@dataclass(frozen=True)
class Allocation:
    """One allocation. ``achieved`` is B diag(w) thrust (Eq. 16), what the vehicle really gets.

    ``achieved``, ``feasible`` and ``saturated`` are derived from the thrust when first read (then kept),
    so a control loop that reads only ``thrust`` does not pay for them.

    Attributes
    ----------
    thrust : ndarray (m,)
        Normalised thrust, finite and within the bounds the allocation was asked to respect.
    achieved, demand : ndarray (k,)
        B diag(w) thrust, and the demand tau that was asked for.
    weights : ndarray (m,)
        The thruster weights w (Eq. 14) the allocation assumed.
    feasible : bool
        max_j |tau_j - achieved_j| <= the allocator's tolerance.
    saturated : ndarray of bool (m,)
        Thrusters at (within 1e-9 of) a bound.
    outcome : Outcome
        How the thrust was found.
    rank_deficient : bool
        B W has lost rank (a DOF no live thruster reaches); the controllable part was allocated.
    fallback : str or None
        Why the method's own solver was replaced by the exact fallback, or ``None``.
    stage : str or None
        For composite methods (``hybrid``), the sub-method that answered.
    rescue : Rescue
        ``Rescue.NONE`` if the method answered itself, else why the safety net answered in its place.
    excitation : float
        The share in [0, 1] of a null-space excitation's amplitude added to the method's thrust
        (:mod:`allocators.excitation`); 0 for a plain allocation. ``achieved`` is unchanged by it.
    method : str
        The registry name of the allocator.
    iterations : int
        Solver iterations (0 for closed forms).
    solve_time : float
        Seconds spent in the method, checks excluded.
    effectiveness, bounds, tolerance
        B, the (lower, upper) bounds the thrust respects and the feasibility tolerance: what the derived
        fields are computed from.
    """

    thrust: np.ndarray
    demand: np.ndarray
    weights: np.ndarray
    outcome: Outcome
    rank_deficient: bool
    fallback: str | None
    stage: str | None
    method: str
    iterations: int
    solve_time: float
    effectiveness: np.ndarray = field(repr=False)
    bounds: tuple[np.ndarray, np.ndarray] = field(repr=False)
    tolerance: float = field(repr=False)
    rescue: Rescue = Rescue.NONE
    excitation: float = 0.0

    @classmethod
    def assemble(cls, common: dict[str, object], **values: object) -> Allocation:
        """An Allocation from all of its fields by name, ``common`` (those a plan's results share) and
        ``values``, without the frozen ``__init__``'s per-field setattr.

        ``allocate`` builds one per call; this takes a third of the dataclass's ``__init__`` there. It is
        the caller's contract to pass every field (the callers, ``Plan._result`` and ``linf``'s checked
        call, do; a test compares the result with ``cls(**values)``).
        """
        allocation = object.__new__(cls)
        fields = allocation.__dict__
        fields.update(common)
        fields.update(values)
        return allocation

    @cached_property
    def achieved(self) -> np.ndarray:
        """B diag(w) thrust (k,), what the thrusters produce."""
        return self.effectiveness @ (self.weights * self.thrust)

    @cached_property
    def feasible(self) -> bool:
        """max_j |tau_j - achieved_j| <= tolerance: the demand was met."""
        return bool(np.abs(self.achieved - self.demand).max(initial=0.0) <= self.tolerance)

    @cached_property
    def saturated(self) -> np.ndarray:
        """Thrusters within SATURATION_TOL of a bound (m,)."""
        return saturated(self.thrust, *self.bounds)

    @property
    def status(self) -> str:
        """Display text derived from ``outcome``, ``rank_deficient``, ``stage`` and ``fallback``."""
        return status_text(
            self.outcome, self.rank_deficient, self.fallback, self.stage, self.feasible, self.rescue
        )

    @property
    def rescued(self) -> bool:
        """Whether the safety net answered in the method's place (``rescue`` is not ``NONE``)."""
        return self.rescue is not Rescue.NONE

    @property
    def unallocated(self) -> np.ndarray:
        """The part of the demand the thrusters do not deliver, demand - achieved."""
        return self.demand - self.achieved


@dataclass(frozen=True)
class AllocationBatch:
    """N allocations as arrays: the fields of :class:`Allocation` with a leading axis of length N.

    ``outcome`` and ``rescue`` hold :class:`Outcome` and :class:`Rescue` codes (int8), ``fallback`` and
    ``stage`` are object arrays of ``str`` or ``None``; ``batch[i]`` is the :class:`Allocation` of row i.
    """

    thrust: np.ndarray
    demand: np.ndarray
    weights: np.ndarray
    outcome: np.ndarray
    rank_deficient: np.ndarray
    fallback: np.ndarray
    stage: np.ndarray
    method: str
    iterations: np.ndarray
    solve_time: np.ndarray
    effectiveness: np.ndarray = field(repr=False)
    bounds: tuple[np.ndarray, np.ndarray] = field(repr=False)
    tolerance: float = field(repr=False)
    rescue: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int8))

    def __post_init__(self) -> None:
        if self.rescue.shape != self.outcome.shape:  # built without rescue codes: every row the method's
            object.__setattr__(self, "rescue", np.zeros(self.outcome.shape, dtype=np.int8))

    @cached_property
    def achieved(self) -> np.ndarray:
        """B diag(w) thrust per row (N, k)."""
        return (self.weights * self.thrust) @ self.effectiveness.T

    @cached_property
    def feasible(self) -> np.ndarray:
        """Per row: the demand met to the tolerance (N,)."""
        return np.max(np.abs(self.achieved - self.demand), axis=1, initial=0.0) <= self.tolerance

    @cached_property
    def saturated(self) -> np.ndarray:
        """Per row and thruster: within SATURATION_TOL of a bound (N, m)."""
        return saturated(self.thrust, *self.bounds)

    def __len__(self) -> int:
        return self.thrust.shape[0]

    def __getitem__(self, row: int) -> Allocation:
        return Allocation(
            thrust=self.thrust[row],
            demand=self.demand[row],
            weights=self.weights[row],
            outcome=Outcome(int(self.outcome[row])),
            rank_deficient=bool(self.rank_deficient[row]),
            fallback=self.fallback[row],
            stage=self.stage[row],
            method=self.method,
            iterations=int(self.iterations[row]),
            solve_time=float(self.solve_time[row]),
            effectiveness=self.effectiveness,
            bounds=self.bounds,
            tolerance=self.tolerance,
            rescue=Rescue(int(self.rescue[row])),
        )

    @property
    def rescued(self) -> np.ndarray:
        """Per row: whether the safety net answered in the method's place (N,) bool."""
        return self.rescue != Rescue.NONE

    @property
    def status(self) -> np.ndarray:
        """Display text per row (object array), derived as for :attr:`Allocation.status`."""
        return np.array(
            [
                status_text(Outcome(int(o)), bool(r), f, s, bool(ok), Rescue(int(n)))
                for o, r, f, s, ok, n in zip(
                    self.outcome,
                    self.rank_deficient,
                    self.fallback,
                    self.stage,
                    self.feasible,
                    self.rescue,
                    strict=True,
                )
            ],
            dtype=object,
        )

    @property
    def unallocated(self) -> np.ndarray:
        return self.demand - self.achieved

    def to_frame(self) -> pd.DataFrame:
        """One row per allocation, vector fields spread over columns ``thrust_1 .. thrust_m`` etc."""
        import pandas as pd

        columns: dict[str, np.ndarray] = {}
        for name in ("demand", "achieved", "thrust", "weights"):
            values = getattr(self, name)
            for j in range(values.shape[1]):
                columns[f"{name}_{j + 1}"] = values[:, j]
        columns.update(
            feasible=self.feasible,
            outcome=np.array([Outcome(int(o)).label for o in self.outcome], dtype=object),
            rescue=np.array([Rescue(int(r)).label for r in self.rescue], dtype=object),
            rank_deficient=self.rank_deficient,
            fallback=self.fallback,
            status=self.status,
            iterations=self.iterations,
            solve_time=self.solve_time,
        )
        frame = pd.DataFrame(columns)
        frame.insert(0, "method", self.method)
        return frame
