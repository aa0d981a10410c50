"""The columns of a closed-loop run, defined once: what ``simulate`` writes and what everything else reads.

:class:`Columns` is built from a vehicle (:meth:`Columns.of_vehicle`) or recovered from a run
(:meth:`Columns.of`, from ``attrs["dofs"]`` and ``attrs["thrusters"]``). Metrics, reports, figures and
the application ask it for column names instead of matching string prefixes. In order:

``t``; the pose ``x, y, psi`` (3 DOF) or ``x, y, z, phi, theta, psi`` (6 DOF) and its reference
``<pose>_d``; the body velocity ``u, v, r`` or ``u, v, w, p, q, r``, its reference ``<velocity>_d`` and
the controller's velocity command ``<velocity>_c``; the errors ``e_<pose>`` (eta_d - eta, angles wrapped
to [-pi, pi)) and ``e_pos`` (the position error's norm over x, y (and z)); per force axis (``X, Y, N``
or ``X, Y, Z, K, M, N``) ``demand_*`` (normalised tau the controller asks for), ``achieved_*``
(B W_known T, the allocator's report) and ``applied_*`` (B delivered, what the vehicle gets); per
thruster ``thrust_i`` (commanded, normalised), ``delivered_i`` (after the thrusters' dynamics and the
true weights; only when the thrusters have dynamics), ``weight_i`` (true) and ``known_weight_i`` (the
allocator's); ``feasible``, ``status``, ``solve_time``. Then, only when their condition is on:
``<pose>_hat, <velocity>_hat`` (the state the controller saw) with sensing, and ``current_x_hat,
current_y_hat`` (the observer's current) when it estimates one; ``current_x, current_y``
(m/s, inertial) with water; ``w_hat_i`` and ``confidence_i`` with estimated fault knowledge.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from plant.vehicles import Vehicle
from plant.vehicles.base import AXES, POSES, VELOCITIES

#: The pose components that are positions (the rest are angles).
POSITIONS = ("x", "y", "z")
#: Roll and pitch, the attitude a 6-DOF run reports apart.
TILT = ("phi", "theta")


def _suffixed(names: tuple[str, ...], suffix: str) -> tuple[str, ...]:
    return tuple(f"{name}_{suffix}" for name in names)


def _prefixed(prefix: str, names: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(f"{prefix}_{name}" for name in names)


@dataclass(frozen=True)
class Columns:
    """The column names of one run (module docstring).

    Parameters
    ----------
    dofs : int
        3 or 6.
    thrusters : int
        m.
    """

    dofs: int
    thrusters: int

    def __post_init__(self) -> None:
        if self.dofs not in POSES:
            raise ValueError(f"a run has 3 or 6 DOFs, got {self.dofs!r}")
        if self.thrusters < 1:
            raise ValueError(f"a run has at least one thruster, got {self.thrusters!r}")

    @classmethod
    def of_vehicle(cls, vehicle: Vehicle) -> Columns:
        """The columns of a run of ``vehicle``."""
        return cls(vehicle.dofs, vehicle.thruster_count)

    @classmethod
    def of(cls, run: pd.DataFrame) -> Columns:
        """The columns of ``run``: from its ``attrs`` (``dofs``, ``thrusters``), which
        :func:`closedloop.simulate` records; a frame read back from CSV has none, and then the pose
        (``z`` present: 6 DOF) and the thrusters ``thrust_1, thrust_2, ...`` present say it."""
        if "dofs" in run.attrs and "thrusters" in run.attrs:
            return cls(int(run.attrs["dofs"]), int(run.attrs["thrusters"]))
        dofs = 6 if "z" in run.columns else 3
        count = 0
        while f"thrust_{count + 1}" in run.columns:
            count += 1
        return cls(dofs, count)

    @property
    def pose(self) -> tuple[str, ...]:
        return POSES[self.dofs]

    @property
    def velocity(self) -> tuple[str, ...]:
        return VELOCITIES[self.dofs]

    @property
    def axes(self) -> tuple[str, ...]:
        return AXES[self.dofs]

    @property
    def state(self) -> tuple[str, ...]:
        """The true state [eta; nu]."""
        return self.pose + self.velocity

    @property
    def reference(self) -> tuple[str, ...]:
        return _suffixed(self.pose, "d")

    @property
    def velocity_reference(self) -> tuple[str, ...]:
        return _suffixed(self.velocity, "d")

    @property
    def velocity_command(self) -> tuple[str, ...]:
        return _suffixed(self.velocity, "c")

    @property
    def errors(self) -> tuple[str, ...]:
        """``e_<pose>``: eta_d - eta, angles wrapped."""
        return _prefixed("e", self.pose)

    @property
    def position_errors(self) -> tuple[str, ...]:
        return _prefixed("e", tuple(c for c in self.pose if c in POSITIONS))

    @property
    def angle_errors(self) -> tuple[str, ...]:
        return _prefixed("e", tuple(c for c in self.pose if c not in POSITIONS))

    @property
    def tilt_errors(self) -> tuple[str, ...]:
        """``e_phi, e_theta`` (empty for 3 DOF)."""
        return _prefixed("e", tuple(c for c in self.pose if c in TILT))

    @property
    def estimate(self) -> tuple[str, ...]:
        """``<state>_hat``: what the controller saw (sensing conditions only)."""
        return _suffixed(self.state, "hat")

    def force(self, kind: str) -> tuple[str, ...]:
        """``demand_*``, ``achieved_*`` or ``applied_*`` per force axis."""
        if kind not in ("demand", "achieved", "applied"):
            raise ValueError(f"a force column is demand, achieved or applied, not {kind!r}")
        return _prefixed(kind, self.axes)

    def per_thruster(self, kind: str) -> tuple[str, ...]:
        """``<kind>_1 .. <kind>_m`` for ``thrust``, ``delivered``, ``weight``, ``known_weight``,
        ``w_hat`` or ``confidence``."""
        if kind not in ("thrust", "delivered", "weight", "known_weight", "w_hat", "confidence"):
            raise ValueError(f"unknown per-thruster column kind {kind!r}")
        return tuple(f"{kind}_{i + 1}" for i in range(self.thrusters))

    @property
    def current(self) -> tuple[str, ...]:
        return ("current_x", "current_y")

    @property
    def current_estimate(self) -> tuple[str, ...]:
        """``current_x_hat, current_y_hat``: the observer's estimate of the current (when it has one)."""
        return _suffixed(self.current, "hat")
