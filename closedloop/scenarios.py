"""Every manoeuvre as data: a trajectory, an initial state, a duration, a fault schedule and the vehicle.

One :class:`Scenario` type and one registry (:func:`names`, :func:`get`) for every vehicle. Odin's
(Sec. 5 of the paper; 3 DOF, ``vehicle="odin"``):

=============  =======================================================  ==============  =========  ========
name           trajectory                                               start           duration   faults
=============  =======================================================  ==============  =========  ========
``circle``     x_d = sin 0.5t, y_d = -cos 0.5t, psi_d = 0.5t (5.1)      (-0.5, -2, 0)   30 s       Sec. 5
``sinusoid``   x_d = 0.2t, y_d = 2 sin 0.5t, psi_d = atan2 (5.2)        (-0.5, -2, 0)   60 s       Sec. 5
``comparison`` the circle (5.3)                                         (0, -1.5, 0)    30 s       none
=============  =======================================================  ==============  =========  ========

The vehicle starts at rest. Sec. 5's schedule (``plant.faults.PAPER_FAULTS``) stops at 30 s; on the 60 s
sinusoid the second fault persists to the end. Sec. 5.3 compares tracking controllers and mentions no
fault, so ``comparison`` is healthy. ``circle-healthy`` and ``sinusoid-healthy`` are the circle and the
sinusoid without faults (not in the paper: the healthy reference of each faulted run, as the Heavy's
twins are); ``comparison`` is healthy already and has no twin.

The BlueROV2 Heavy's (6 DOF, ``vehicle="bluerov2-heavy"``), each with the faults of issue 14
(:data:`HEAVY_FAULTS`: W = I up to 10 s; a vertical thruster, 5, bow starboard, dead from 10 s; from
20 s also a horizontal one, 1, bow starboard, at 50 %, to the end; intervals closed on the right, as
in Sec. 5) and a healthy twin ``<name>-healthy``:

=====================  ==================================================================  =========
name                   trajectory (NED, z down; level, heading along the path)             duration
=====================  ==================================================================  =========
``helix``              radius 1.5 m at 0.1 rad/s (0.15 m/s), sinking 5 cm/s from 1 m depth  60 s
``lawnmower``          4 m legs along x at 0.2 m/s, 1.5 m apart (semicircle turns), 2 m    80 s
``station-keeping``    hold (0, 0, 2 m, level, heading 0) from a 0.3 m / 10 deg offset      40 s
``helix-fast``         the helix at 0.4 rad/s (0.6 m/s), sinking 15 cm/s                   60 s
=====================  ==================================================================  =========

The Heavy's speeds are **our choice**: a fraction of what it can do, so a healthy vehicle tracks with
margin. Flat out in pure surge it gives 129.7 N, the optimum of the linear programme max X subject to
Y = Z = K = M = N = 0 and each T200 within [-40.2, 51.5] N (scipy HiGHS over
``plant.vehicles.bluerov2_heavy().thrust_matrix``; the reverse limit binds on two horizontal
thrusters, and the verticals must cancel the pitch moment of the horizontals 8.5 cm below the CG), and
X_u u + X_u|u| u^2 = 129.7 N (13.7 and 141 N s/m, N s^2/m^2) gives 0.91 m/s
(``tests/test_scenarios.py`` recomputes both). The helix, lawnmower and station keeping are gentle:
the commanded thrust stays below a third of the range even under the faults, so the faults show as
transients (with ``linf`` and accommodation the helix's attitude error after the faults peaks at
0.5 deg, without accommodation at 11 deg; ``tests/test_simulate.py``), not as saturation.
``helix-fast`` is the demanding variant, added so that the faults matter: at 0.6 m/s (66 % of the
flat-out 0.91 m/s) the healthy vehicle commands up to half the range, the faulted one with
accommodation about three quarters, and an allocator told the thrusters are healthy saturates them.
Trajectories have analytic first and second derivatives; the lawnmower's path curvature, and so its
acceleration, jumps where a leg meets a turn (the controller sees a step of the feed-forward there,
like an autopilot following waypoints).

A scenario of your own is one line:
``Scenario("mine", Circle(radius=2.0), initial=(0, -2.5, 0), duration=40.0, faults=my_schedule)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from closedloop.trajectories import Circle, Helix, Hold, Lawnmower, Sinusoid, Trajectory
from plant.faults import PAPER_FAULTS, FaultSchedule, healthy

#: The issue's fault schedule for 8 thrusters: vertical 5 dead from 10 s, horizontal 1 at 50 % from 20 s.
HEAVY_FAULTS = FaultSchedule(
    weights=((1.0,) * 8, (1.0, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0), (0.5, 1.0, 1.0, 1.0, 0.0, 1.0, 1.0, 1.0)),
    ends=(10.0, 20.0),
)


@dataclass(frozen=True)
class Scenario:
    """What to track, from where, for how long, which thruster faults really happen, and on which vehicle.

    Parameters
    ----------
    name : str
        The registry name.
    trajectory : Trajectory
        eta_d(t) with its derivatives, 3 or 6 components like ``initial``.
    initial : tuple of float
        The pose at t = 0: (x, y, psi) for a 3-DOF vehicle, (x, y, z, phi, theta, psi) for 6 DOF.
    duration : float
        Seconds.
    faults : FaultSchedule
        The true weights W(t) (default: Odin's four thrusters healthy).
    vehicle : str
        The name of the ``plant.vehicles`` vehicle it is written for (``simulate`` runs it there by
        default).
    initial_velocity : tuple of float, optional
        nu at t = 0, as many entries as ``initial`` (default: at rest).
    description : str
        One line.
    """

    name: str
    trajectory: Trajectory
    initial: tuple[float, ...]
    duration: float
    faults: FaultSchedule = field(default_factory=healthy)
    vehicle: str = "odin"
    initial_velocity: tuple[float, ...] | None = None
    description: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.duration) and self.duration > 0.0):
            raise ValueError(f"scenario {self.name!r}: duration must be positive, got {self.duration!r}")
        if len(self.initial) not in (3, 6):
            raise ValueError(
                f"scenario {self.name!r}: the initial pose needs 3 (x, y, psi) or 6 entries, "
                f"got {len(self.initial)}"
            )
        velocity = (0.0,) * len(self.initial) if self.initial_velocity is None else self.initial_velocity
        if len(velocity) != len(self.initial):
            raise ValueError(
                f"scenario {self.name!r}: initial pose and velocity need as many entries, got "
                f"{len(self.initial)} and {len(velocity)}"
            )
        state = np.array([*self.initial, *velocity], dtype=float)
        if not np.all(np.isfinite(state)):
            raise ValueError(
                f"scenario {self.name!r}: the initial state must be finite, got {state.tolist()}"
            )
        object.__setattr__(self, "initial", tuple(float(x) for x in self.initial))
        object.__setattr__(self, "initial_velocity", tuple(float(x) for x in velocity))

    @property
    def dofs(self) -> int:
        """3 or 6, from the initial pose."""
        return len(self.initial)

    @property
    def initial_state(self) -> np.ndarray:
        """[eta_0; nu_0]."""
        velocity = self.initial_velocity if self.initial_velocity is not None else ()
        return np.array([*self.initial, *velocity], dtype=float)

    def healthy(self) -> Scenario:
        """The same manoeuvre without fault: ``<name>-healthy``."""
        return replace(
            self,
            name=f"{self.name}-healthy",
            faults=FaultSchedule(((1.0,) * self.faults.thrusters,)),
            description=f"{self.description}; no fault",
        )


CIRCLE = Scenario(
    "circle",
    Circle(),
    initial=(-0.5, -2.0, 0.0),
    duration=30.0,
    faults=PAPER_FAULTS,
    description="Sec. 5.1, Figs. 9-11: circle of radius 1 m at 0.5 rad/s under the Sec. 5 faults",
)
SINUSOID = Scenario(
    "sinusoid",
    Sinusoid(),
    initial=(-0.5, -2.0, 0.0),
    duration=60.0,
    faults=PAPER_FAULTS,
    description="Sec. 5.2, Figs. 12-14: sinusoid, heading along the path, Sec. 5 faults (the last persists)",
)
STRAIGHT = Scenario(
    "straight",
    Sinusoid(speed=0.3, amplitude=0.0),
    initial=(0.0, 0.0, 0.0),
    duration=30.0,
    faults=PAPER_FAULTS,
    description="a steady straight run at 0.3 m/s, heading 0, under the Sec. 5 faults: nearly constant thrust"
    " (issue 18's steady manoeuvre, where the motion alone does not tell the thrusters apart)",
)
COMPARISON = Scenario(
    "comparison",
    Circle(),
    initial=(0.0, -1.5, 0.0),
    duration=30.0,
    description="Sec. 5.3, Fig. 15: the circle from (0, -1.5, 0), no fault, to compare controllers",
)
HEAVY = "bluerov2-heavy"
HELIX = Scenario(
    "helix",
    Helix(),
    initial=(0.2, -0.2, 0.8, 0.0, 0.0, 0.1),
    duration=60.0,
    faults=HEAVY_FAULTS,
    vehicle=HEAVY,
    description="descending helix, r = 1.5 m, 0.15 m/s, 5 cm/s down; 5 dead from 10 s, 1 half from 20 s",
)
LAWNMOWER = Scenario(
    "lawnmower",
    Lawnmower(),
    initial=(-0.3, -0.3, 1.8, 0.0, 0.0, 0.0),
    duration=80.0,
    faults=HEAVY_FAULTS,
    vehicle=HEAVY,
    description="survey at 2 m depth, 4 m legs 1.5 m apart at 0.2 m/s; the helix's faults",
)
STATION_KEEPING = Scenario(
    "station-keeping",
    Hold(),
    initial=(0.3, -0.2, 2.2, 0.0, 0.0, math.radians(10.0)),
    duration=40.0,
    faults=HEAVY_FAULTS,
    vehicle=HEAVY,
    description="hold (0, 0, 2 m, level, heading 0) from an offset; the helix's faults",
)
HELIX_FAST = Scenario(
    "helix-fast",
    Helix(rate=0.4, sink=0.15),
    initial=(0.2, -0.2, 0.8, 0.0, 0.0, 0.1),
    duration=60.0,
    faults=HEAVY_FAULTS,
    vehicle=HEAVY,
    description="the helix four times as fast, 0.6 m/s, 15 cm/s down; the helix's faults",
)

SCENARIOS: dict[str, Scenario] = {
    **{s.name: s for own in (CIRCLE, SINUSOID, STRAIGHT) for s in (own, own.healthy())},
    COMPARISON.name: COMPARISON,
    **{s.name: s for own in (HELIX, LAWNMOWER, STATION_KEEPING, HELIX_FAST) for s in (own, own.healthy())},
}


class UnknownScenarioError(KeyError):
    """A scenario name the registry does not know; the message lists every known one."""

    def __str__(self) -> str:  # KeyError would print the message with quotes
        return str(self.args[0])


def names(vehicle: str | None = None) -> list[str]:
    """Every built-in scenario name, or only those written for ``vehicle``."""
    return [name for name, s in SCENARIOS.items() if vehicle is None or s.vehicle == vehicle]


def get(scenario: str | Scenario) -> Scenario:
    """A built-in scenario by name (a :class:`Scenario` passes through).

    Raises
    ------
    UnknownScenarioError
        If ``scenario`` is not registered (a ``KeyError``); the message lists every name.
    """
    if isinstance(scenario, Scenario):
        return scenario
    if scenario not in SCENARIOS:
        raise UnknownScenarioError(f"unknown scenario {scenario!r}; valid names: {', '.join(SCENARIOS)}")
    return SCENARIOS[scenario]
