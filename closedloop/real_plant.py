"""Any vehicle's plant under :class:`~closedloop.conditions.Conditions`: thruster dynamics, then the water.

Per step, with the command T_c held over [t_k, t_k + dt):

1. thrusters: ``plant.thruster_dynamics.deliver`` with the vehicle's own thruster model (the Heavy's
   T200 lag and rate limit; Odin has none, the paper models none), its lag and rate limit replaced by
   the conditions' when they set thruster dynamics, clipped to the vehicle's bounds; the delivered
   thrust is the motors' value at t_k + dt times the TRUE weights. Without any dynamics it is
   w_true T_c, exactly;
2. the vehicle moves under tau = force_scale B_bar delivered: :meth:`plant.vehicles.Vehicle.stepper`
   (RK4 or CasADi) in still water, else RK4 of :meth:`plant.vehicles.Vehicle.rhs` in the water with
   the current held over the step (the relative-velocity model of ``plant.environment`` on Odin,
   ``plant.rigid_body.fossen_6dof`` in 6 DOF, compiled by :class:`closedloop.compiled.CompiledModel`
   where CasADi is installed: the same equations to rounding), after which the current advances one
   Gauss-Markov step.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from closedloop.compiled import CompiledModel
from closedloop.conditions import Conditions
from plant.environment import GaussMarkovCurrent, Water
from plant.integrators import Method
from plant.thruster_dynamics import ThrusterModel, deliver
from plant.vehicles import Vehicle


def thruster_model(vehicle: Vehicle, conditions: Conditions) -> ThrusterModel:
    """The vehicle's thruster model (limits, dead band), with the conditions' lag and rate limit if they set
    any."""
    own = vehicle.thrusters.model
    if not conditions.has_thruster_dynamics:
        return own
    return replace(
        own, time_constant=conditions.thruster_time_constant, rate_limit=conditions.thruster_rate_limit
    )


def has_dynamics(model: ThrusterModel) -> bool:
    """True when thrust lags its command or is rate-limited."""
    return model.time_constant > 0.0 or math.isfinite(model.rate_limit)


class ConditionedPlant:
    """``vehicle`` stepped under ``conditions`` (module docstring); ``rng`` draws the current's fluctuation.

    Parameters
    ----------
    vehicle : Vehicle
        What moves (its parameters, thrusters and bounds).
    conditions : Conditions
        The thruster and water fields are used.
    dt : float
        The step [s].
    method : str
        ``rk4``, ``casadi`` or ``casadi-rk``; in water only ``rk4``.
    rng : numpy.random.Generator
        The source of the current's fluctuation.
    """

    def __init__(
        self, vehicle: Vehicle, conditions: Conditions, dt: float, method: Method, rng: np.random.Generator
    ) -> None:
        if conditions.has_water and method != "rk4":
            raise ValueError(
                f"current, external force and quadratic damping integrate with rk4 only, not {method!r}"
            )
        self.vehicle = vehicle
        self.conditions = conditions
        self.dt = dt
        self.thrusters = thruster_model(vehicle, conditions)
        self.has_thruster_dynamics = has_dynamics(self.thrusters)
        self._lower, self._upper = vehicle.bounds
        self._step = vehicle.stepper(dt, method)
        # in water: RK4 of the relative-velocity model with the current held over the step, compiled
        # (closedloop.compiled; equal to Vehicle.step_in_water to rounding) where CasADi is installed
        self._in_water = CompiledModel(
            vehicle,
            dt,
            current=True,
            water=Water(external_force=conditions.external_force, quadratic=conditions.quadratic_damping),
        )
        self._motors = np.zeros(vehicle.thruster_count)
        self._current = GaussMarkovCurrent(
            conditions.current, conditions.current_std, conditions.current_time_constant, dt, rng
        )

    @property
    def motors(self) -> np.ndarray:
        """The motors' present normalised thrust (before the weights)."""
        return self._motors

    @property
    def current(self) -> np.ndarray:
        """The current [m/s] (inertial V_x, V_y) over the next step."""
        return self._current.value

    def step(
        self, state: np.ndarray, thrust: np.ndarray, weights: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(next state, delivered thrust) for the commanded normalised ``thrust`` under true ``weights``."""
        if self.has_thruster_dynamics:
            self._motors, delivered = deliver(
                thrust, self._motors, weights, self.dt, self.thrusters, self._lower, self._upper
            )
        else:
            delivered = weights * thrust
        tau = self.vehicle.force(delivered)
        if not self.conditions.has_water:
            return self._step(state, tau), delivered
        following = self._in_water.step(np.concatenate([state, self._current.value]), tau)
        self._current.advance()
        return following, delivered
