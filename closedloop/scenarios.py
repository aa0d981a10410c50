"""Sec. 5's manoeuvres as data: a trajectory, an initial posture, a duration and a fault schedule.

=============  =======================================================  ==============  =========  ========
name           trajectory                                               start           duration   faults
=============  =======================================================  ==============  =========  ========
``circle``     x_d = sin 0.5t, y_d = -cos 0.5t, psi_d = 0.5t (5.1)      (-0.5, -2, 0)   30 s       Sec. 5
``sinusoid``   x_d = 0.2t, y_d = 2 sin 0.5t, psi_d = atan2 (5.2)        (-0.5, -2, 0)   60 s       Sec. 5
``comparison`` the circle (5.3)                                         (0, -1.5, 0)    30 s       none
=============  =======================================================  ==============  =========  ========

The vehicle starts at rest. Sec. 5's schedule (``plant.faults.PAPER_FAULTS``) stops at 30 s; on the 60 s
sinusoid the second fault persists to the end. Sec. 5.3 compares tracking controllers and mentions no
fault, so ``comparison`` is healthy. A scenario of your own is one line:
``Scenario("mine", Circle(radius=2.0), initial=(0, -2.5, 0), duration=40.0, faults=my_schedule)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from closedloop.trajectories import Circle, Sinusoid, Trajectory
from plant.faults import PAPER_FAULTS, FaultSchedule, healthy


@dataclass(frozen=True)
class Scenario:
    """What to track, from where, for how long, and which thruster faults really happen."""

    name: str
    trajectory: Trajectory
    initial: tuple[float, float, float]  # posture (x, y, psi) at t = 0
    duration: float
    faults: FaultSchedule = field(default_factory=healthy)
    initial_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)  # (u, v, r) at t = 0
    description: str = ""

    def __post_init__(self) -> None:
        if not self.duration > 0.0:
            raise ValueError(f"scenario {self.name!r}: duration must be positive, got {self.duration!r}")
        if len(self.initial) != 3 or len(self.initial_velocity) != 3:
            raise ValueError(f"scenario {self.name!r}: initial posture and velocity need 3 entries each")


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
COMPARISON = Scenario(
    "comparison",
    Circle(),
    initial=(0.0, -1.5, 0.0),
    duration=30.0,
    description="Sec. 5.3, Fig. 15: the circle from (0, -1.5, 0), no fault, to compare controllers",
)

SCENARIOS: dict[str, Scenario] = {s.name: s for s in (CIRCLE, SINUSOID, COMPARISON)}


def names() -> list[str]:
    """The built-in scenario names."""
    return list(SCENARIOS)


def get(scenario: str | Scenario) -> Scenario:
    """A built-in scenario by name (a :class:`Scenario` passes through)."""
    if isinstance(scenario, Scenario):
        return scenario
    if scenario not in SCENARIOS:
        raise KeyError(f"unknown scenario {scenario!r}; valid names: {', '.join(SCENARIOS)}")
    return SCENARIOS[scenario]
