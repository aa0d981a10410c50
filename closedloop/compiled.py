"""The model the estimators believe, compiled once per run: rhs, one RK4 step and d rhs / d state.

The observer (:mod:`closedloop.navigation`) re-runs its model over the last d / dt steps whenever a
late reading arrives (about 1.25 extra RK4 steps per control step under ``harbour``: the USBL's 0.3 s,
the DVL's 50 ms and the depth sensor's 20 ms), linearises it once per step, and the fault estimator
(:mod:`estimation.faults`) evaluates its drift once per step. In Python the Heavy's right-hand side
costs about 45 us a call and the CasADi Jacobian, called as a Function with numpy arguments, about
250 us (most of it the conversion of the arguments), so these model calls were most of the cost of a
harbour run. :class:`CompiledModel` evaluates the same expressions (the vehicle's own
:meth:`plant.vehicles.Vehicle.casadi_rhs`, built from the same equations as its numpy ``rhs``, and
CasADi's exact Jacobian of it) as CasADi SX Functions in place, through ``Function.buffer`` (no
argument conversion): a few microseconds a call. The RK4 step is :func:`plant.integrators.rk4_step`
itself, written over SX. They agree with the numpy right-hand side to rounding (``tests/test_compiled.py``:
1e-12 relative on random states); a run through them agrees with the numpy model's run to 1e-9 relative.

Without the optional ``casadi`` extra the model falls back to the vehicle's numpy ``rhs``, RK4 over it
and :meth:`~plant.vehicles.Vehicle.jacobian`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from functools import cached_property
from typing import Any

import numpy as np

from estimation.observer import numerical_jacobian
from plant.environment import Water
from plant.integrators import rk4_step
from plant.optional import casadi
from plant.rigid_body import RigidBodyParameters, check_pitch, fossen_6dof
from plant.vehicles import Vehicle

#: Water without current, external force or quadratic damping (the observer's model).
STILL_WATER = Water()


class _InPlace:
    """A CasADi Function of dense vector arguments evaluated through its buffer into one dense output."""

    def __init__(self, function: Any, sizes: tuple[int, ...], shape: tuple[int, ...]) -> None:
        self._arguments = [np.zeros(size) for size in sizes]
        self._result = np.zeros(int(np.prod(shape)))
        self._shape = shape
        buffer, self._trigger = function.buffer()
        for i, argument in enumerate(self._arguments):
            buffer.set_arg(i, argument.data)
        buffer.set_res(0, self._result.data)
        self._buffer = buffer  # keeps the buffer (and the views into our arrays) alive

    def __call__(self, *arguments: np.ndarray) -> np.ndarray:
        for target, value in zip(self._arguments, arguments, strict=True):
            target[:] = value
        self._trigger()
        if len(self._shape) == 1:
            return self._result.copy()
        return self._result.reshape(self._shape[::-1]).T.copy()  # CasADi writes column-major


class CompiledModel:
    """``rhs``, ``step`` (RK4 over ``dt``) and ``jacobian`` of ``vehicle`` (module docstring).

    Parameters
    ----------
    vehicle : Vehicle
        The believed vehicle.
    dt : float
        The step of :meth:`step`.
    current : bool
        False: the vehicle in still water, functions of the state [eta; nu]. True: in a horizontal
        current (V_x, V_y) (inertial, m/s) through the relative velocity
        (:meth:`plant.vehicles.Vehicle.rhs` with :class:`plant.environment.Water`), functions of
        [eta; nu; V_x; V_y] returning [eta; nu]' (the observer's model with a current state,
        ``closedloop.navigation``); the Jacobian then has the current's two columns too. Compiled for
        6 DOF; Odin's relative-velocity model (``plant.environment.rhs_in_water``) is numpy only, so
        for it the numpy fallback is used, with a central-difference Jacobian.
    water : Water
        With ``current``: the rest of the water (external force, damping shape) the model moves in; its
        own ``current`` is ignored (the state's last two entries are the current). The plant steps
        through this (:class:`closedloop.real_plant.ConditionedPlant`), the observer with still water's
        defaults.
    """

    def __init__(
        self, vehicle: Vehicle, dt: float, *, current: bool = False, water: Water = STILL_WATER
    ) -> None:
        self.vehicle = vehicle
        self.dt = float(dt)
        self.current = current
        self.water = water
        self._pitch = vehicle.dofs == 6

    @cached_property
    def _functions(self) -> tuple[Callable[..., np.ndarray], ...]:
        """(rhs, step, jacobian), built on first use (a run that never estimates pays nothing)."""
        vehicle, n, k = self.vehicle, 2 * self.vehicle.dofs, self.vehicle.dofs
        if not self.compiled:
            rhs = self._numpy_rhs
            return (
                rhs,
                lambda z, tau: rk4_step(lambda s: rhs(np.concatenate([s, z[n:]]), tau), z[:n], self.dt),
                vehicle.jacobian if not self.current else lambda z, tau: numerical_jacobian(rhs, z, tau),
            )
        ca = casadi()
        size = n + 2 if self.current else n
        model, tau = ca.SX.sym("state", size), ca.SX.sym("tau", k)
        f: Any
        if self.current:
            parameters = vehicle.parameters
            assert isinstance(parameters, RigidBodyParameters)  # compiled only in 6 DOF (see compiled)
            water: Any = replace(self.water, current=(model[n], model[n + 1]))  # SX: generic equations

            def in_current(state: Any, force: Any) -> Any:
                return ca.vertcat(
                    *fossen_6dof(
                        ca.vertsplit(state),
                        ca.vertsplit(force),
                        parameters,
                        ca.cos,
                        ca.sin,
                        ca.fabs,
                        water,
                        vehicle.reference_speed,
                    )
                )

            f = in_current
        else:
            f = vehicle.casadi_rhs()
        derivative = f(model[:n], tau)
        following = rk4_step(lambda s: f(s, tau), model[:n], self.dt)
        jacobian = ca.densify(ca.jacobian(derivative, model))
        return (
            _InPlace(ca.Function("rhs", [model, tau], [derivative]), (size, k), (n,)),
            _InPlace(ca.Function("rk4", [model, tau], [following]), (size, k), (n,)),
            _InPlace(ca.Function("jacobian", [model, tau], [jacobian]), (size, k), (n, size)),
        )

    def _numpy_rhs(self, model: np.ndarray, tau: np.ndarray) -> np.ndarray:
        n = 2 * self.vehicle.dofs
        if not self.current:
            return self.vehicle.rhs(model, tau)
        water = replace(self.water, current=(float(model[n]), float(model[n + 1])))
        return self.vehicle.rhs(model[:n], tau, water)

    @cached_property
    def compiled(self) -> bool:
        """True when the CasADi Functions are used (False: the numpy fallback: no ``casadi``, or Odin in
        a current)."""
        if self.current and self.vehicle.dofs != 6:
            return False
        try:
            casadi()
        except ImportError:
            return False
        return True

    def _checked(self, state: np.ndarray) -> None:
        if self._pitch:
            check_pitch(float(state[4]))

    def rhs(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """d [eta; nu] / dt at (state, tau), as :meth:`plant.vehicles.Vehicle.rhs`; ``state`` is [eta; nu],
        or [eta; nu; V_x; V_y] with ``current``."""
        self._checked(state)
        return self._functions[0](state, tau)

    def step(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """[eta; nu] after one RK4 step of :meth:`rhs` over ``dt`` with ``tau`` (and the current) held."""
        self._checked(state)
        return self._functions[1](state, tau)

    def jacobian(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """d rhs / d state at (state, tau): (n, n), or (n, n + 2) with ``current``."""
        self._checked(state)
        return self._functions[2](state, tau)
