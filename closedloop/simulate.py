"""``simulate(scenario, ...)``: the closed loop of Figs. 2 and 5 for any vehicle, one DataFrame row per step.

Per step k, at t_k = k dt, with everything zero-order held over [t_k, t_k + dt):

1. the controller maps the state it sees (the true one, or the observer's estimate under sensing
   conditions) and the reference to tau (N, N m);
2. tau is normalised, tau_bar = tau / force_scale (Eq. 11's tau_m on Odin), and allocated under the
   weights the allocator is told (``fault_knowledge``): the true W(t_k), healthy weights, or an online
   estimate;
3. the plant (:class:`closedloop.real_plant.ConditionedPlant`) moves under the REAL faults: the
   thrusters' dynamics (the vehicle's own, or the conditions'), then one RK4 step of the vehicle's
   equations of motion (Eq. 1 on Odin, Fossen's 6-DOF model on the Heavy) in still water or in the
   conditions' current, external force and damping, through the relative velocity on every vehicle.

The columns are :class:`closedloop.schema.Columns`; ``DataFrame.attrs`` records scenario, vehicle,
dofs, thrusters, controller, allocator, fault_knowledge, conditions, seed, dt, integrator, rate_box and
the thrust ``bounds`` (lower, upper),
and with ``fault_knowledge="estimated"`` ``detections``: a list of ``{"thruster": i (1-based, as in
weight_i), "time": s, "weight": w_hat at detection}``.

Every argument means the same on every vehicle. ``conditions`` (:mod:`closedloop.conditions`): a
:class:`~closedloop.conditions.Conditions` or a preset name (``ideal``, ``lab-tank``, ``harbour``); under
sensing conditions the controller runs on the EKF of :mod:`closedloop.navigation` (seeded, noisy, slow,
delayed readings), never on the true state. With ``quadratic_damping`` on, the plant's drag is
(partly) quadratic and the controller, observer and fault estimator believe the vehicle's linear model
(:meth:`plant.vehicles.Vehicle.linear_model`), unless ``model`` says otherwise. ``fault_knowledge``
(:mod:`closedloop.fault_knowledge`): ``"true"`` (the paper's fault accommodation), ``"none"`` (healthy
weights, the plant keeps its faults) or ``"estimated"`` (online, from the motion).

The default allocator is ``linf`` (:data:`closedloop.allocation.DEFAULT_ALLOCATOR`) on every vehicle and
for every fault knowledge: the exact minimum of the largest thrust (Eq. 18), deterministic (no seed),
with the asymmetric bounds of real thrusters, and the cheapest exact method per call on a cached plan.
The paper's Odin runs use ``hybrid`` (Fig. 6) with fault accommodation and the pseudo-inverse ``pinv``
without: name them (``allocator="hybrid"`` / ``"pinv"``) to reproduce its figures, as
``auv_alloc.experiments`` does.

Determinism: a run depends only on its arguments. ``seed`` (an integer) seeds the sensors, the initial
fix of the observer, the current's fluctuation and a QPSO-based allocator built by name; ``seed=None``
leaves all of them unseeded. An :class:`~allocators.base.Allocator` instance passed in is used as it
is, after :func:`closedloop.allocation.check_allocator`. With ``conditions`` ideal and faults
``"true"`` or ``"none"`` Odin's frame is bit-identical to the paper's harness.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np
import pandas as pd

import allocators
import controllers
from allocators.excitation import Excitation, Excited
from closedloop import conditions as presets
from closedloop.allocation import build_allocator
from closedloop.compiled import CompiledModel
from closedloop.conditions import Conditions
from closedloop.fault_knowledge import FaultKnowledge, check_knowledge
from closedloop.navigation import TUNING, Navigation, navigation
from closedloop.real_plant import ConditionedPlant
from closedloop.scenarios import Scenario, get
from closedloop.schema import Columns
from controllers.base import Reference, wrap_angle
from controllers.models import ModelView, model_of
from plant import vehicles
from plant.integrators import Method
from plant.parameters import OdinParameters
from plant.rigid_body import RigidBodyParameters
from plant.thruster_dynamics import command_reach
from plant.vehicles import Vehicle

#: RK4's stability limit on the negative real axis: |lambda dt| <= 2.785 (Butcher, *Numerical Methods
#: for Ordinary Differential Equations*, the stability region of the classical fourth-order method).
RK4_STABILITY = 2.785


def check_step(dt: float, duration: float, vehicle: Vehicle) -> None:
    """Refuse a step the run or the integrator cannot hold.

    ``dt`` must be positive, finite and not longer than ``duration``; and dt |lambda|_max must stay
    within RK4's real-axis stability limit, lambda the eigenvalues of the vehicle's equations of motion
    linearised at rest in still water, with the quadratic damping linearised at the vehicle's reference
    speeds (:meth:`plant.vehicles.Vehicle.fastest_rate`). Beyond it the integration itself diverges
    (``dt = 5`` s took the Heavy to 1.9e10 m) whatever the controller does.

    Raises
    ------
    ValueError
        Naming ``dt`` and the limit it broke.
    """
    if not (math.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt must be positive and finite, got {dt!r}")
    if not (math.isfinite(duration) and duration > 0.0):
        raise ValueError(f"duration must be positive and finite, got {duration!r}")
    if dt > duration:
        raise ValueError(f"dt = {dt!r} s is longer than the duration {duration!r} s: not even one step")
    limit = RK4_STABILITY / vehicle.fastest_rate()
    if dt > limit:
        raise ValueError(
            f"dt = {dt!r} s is beyond RK4's stability limit for vehicle {vehicle.name!r}: its fastest "
            f"linearised rate is {vehicle.fastest_rate():.3g} /s, so dt must be at most "
            f"{RK4_STABILITY} / {vehicle.fastest_rate():.3g} = {limit:.3g} s"
        )


def _vehicle(case: Scenario, vehicle: str | Vehicle | None, parameters: Any) -> Vehicle:
    chosen = vehicles.get(case.vehicle if vehicle is None else vehicle)
    if parameters is not None:
        chosen = vehicles.with_parameters(chosen, parameters)
    if case.dofs != chosen.dofs:
        raise ValueError(
            f"scenario {case.name!r} is a {case.dofs}-DOF scenario and vehicle {chosen.name!r} has "
            f"{chosen.dofs} DOFs; its scenarios are {', '.join(_scenarios_of(chosen))}"
        )
    if case.faults.thrusters != chosen.thruster_count:
        raise ValueError(
            f"scenario {case.name!r} has faults for {case.faults.thrusters} thrusters, "
            f"vehicle {chosen.name!r} has {chosen.thruster_count}"
        )
    return chosen


def _scenarios_of(vehicle: Vehicle) -> list[str]:
    from closedloop.scenarios import names

    return names(vehicle.name) or ["none built in"]


def _believed(
    vehicle: Vehicle, world: Conditions, model: OdinParameters | RigidBodyParameters | None
) -> Vehicle:
    """The vehicle the controller, observer and fault estimator believe in."""
    if model is None:
        return (
            replace(vehicle, parameters=vehicle.linear_model()) if world.quadratic_damping > 0.0 else vehicle
        )
    return vehicles.with_parameters(vehicle, model)


def _references(view: ModelView, eta: np.ndarray, eta_dot: np.ndarray, eta_ddot: np.ndarray) -> tuple:
    """q_d and q_d' for every sample: vectorised in 3 DOF, per sample in 6."""
    if view.dofs == 3:
        return view.body_reference(eta, eta_dot, eta_ddot)
    pairs = [view.body_reference(eta[k], eta_dot[k], eta_ddot[k]) for k in range(eta.shape[0])]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def _fault_model(believed: Vehicle, dt: float, seen_by: Navigation) -> Callable[..., np.ndarray]:
    """The fault estimator's model: the believed vehicle in the current the observer estimates (still
    water before its first estimate, or when nothing is estimated); it reads the thrust holding
    against a current as drag, not as a lost thruster."""
    still = CompiledModel(believed, dt)
    in_current = CompiledModel(believed, dt, current=True)

    def model(state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        current = seen_by.current
        return (
            still.rhs(state, tau)
            if current is None
            else in_current.rhs(np.concatenate([state, current]), tau)
        )

    return model


def simulate(
    scenario: str | Scenario,
    *,
    vehicle: str | Vehicle | None = None,
    allocator: str | allocators.Allocator | None = None,
    controller: str | controllers.Controller = "cascaded",
    conditions: str | Conditions | None = None,
    fault_knowledge: str = "true",
    seed: int | None = 0,
    duration: float | None = None,
    dt: float = 0.01,
    parameters: OdinParameters | RigidBodyParameters | None = None,
    model: OdinParameters | RigidBodyParameters | None = None,
    integrator: Method = "rk4",
    anti_windup: bool = True,
    rate_box: bool = False,
    allocator_options: dict[str, Any] | None = None,
    controller_options: dict[str, Any] | None = None,
    excitation: Excitation | None = None,
) -> pd.DataFrame:
    """Run ``scenario`` in closed loop on ``vehicle``; one row per step (see the module docstring).

    Parameters
    ----------
    scenario : str or Scenario
        A name of ``closedloop.scenarios.names()`` or a :class:`~closedloop.scenarios.Scenario`.
    vehicle : str or Vehicle, optional
        What runs it (default: the scenario's own); it must have the scenario's DOFs and thrusters.
    allocator : str or Allocator, optional
        A registry name (built for the vehicle's effectiveness and bounds) or an instance (checked
        against the vehicle's shape and bounds); default ``linf``.
    controller : str or Controller
        A name of ``controllers.names(model)`` or an instance (used as it is, after ``reset``).
    conditions : str or Conditions, optional
        A preset name or Conditions (default ideal).
    fault_knowledge : str
        ``"true"``, ``"none"``, ``"estimated"`` or ``"identified"`` (:mod:`closedloop.fault_knowledge`).
    seed : int or None
        Seeds every random source of the run; ``None``: none is seeded.
    duration : float, optional
        Seconds; default the scenario's.
    dt : float
        The control and integration step [s]; refused by :func:`check_step` if the integrator cannot
        hold it.
    parameters : OdinParameters or RigidBodyParameters, optional
        The simulated vehicle's parameters (default: the vehicle's own).
    model : OdinParameters or RigidBodyParameters, optional
        What the controller, observer and fault estimator believe (default: the simulated vehicle, or
        its linear model when the conditions make the damping quadratic).
    integrator : str
        ``rk4``, ``casadi`` (CVODES) or ``casadi-rk``; in water only ``rk4``.
    anti_windup : bool
        When the allocator reports the demand not met (``feasible`` False), the controller's
        integrators and adaptive estimates keep their values for that step (conditional integration,
        :meth:`controllers.Controller.hold`). The paper does not discuss windup, but its integral terms
        charge up without bound while thrusters saturate: with ``anti_windup=False`` the cascaded
        controller's RMS error on Odin's circle with ``linf`` is metres instead of microns.
    rate_box : bool
        Each step the allocator also gets the per-call bounds the thrusters' rate limit allows, the
        motors' present thrust +- :func:`plant.thruster_dynamics.command_reach` (intersected with the
        static bounds), so it commands only what the rate limit lets through unclipped; without a rate
        limit the box is the static bounds.
    allocator_options, controller_options : dict, optional
        Keyword options of ``allocators.create`` and ``controllers.create`` (names only).
    excitation : Excitation, optional
        Null-space excitation added to every allocation at t_k (:class:`allocators.excitation.Excited`);
        the frame then has a column ``excitation`` (the applied share) and ``attrs["excitation"]``.

    Returns
    -------
    pandas.DataFrame
        One row per step, the columns of :class:`closedloop.schema.Columns`.

    Raises
    ------
    ValueError
        Before any step, for a scenario the vehicle cannot run, an allocator that does not fit it, an
        unknown ``fault_knowledge``, or a step :func:`check_step` refuses.
    KeyError
        For an unknown scenario, vehicle, allocator, controller or preset name (listing the valid ones).
    """
    case = get(scenario)
    world = presets.get(conditions)
    knowledge = check_knowledge(fault_knowledge)
    plant_vehicle = _vehicle(case, vehicle, parameters)
    span = case.duration if duration is None else duration
    check_step(dt, span, plant_vehicle)
    believed = _believed(plant_vehicle, world, model)
    view = model_of(believed.parameters)
    control = (
        controller
        if isinstance(controller, controllers.Controller)
        else controllers.create(controller, believed.parameters, **(controller_options or {}))
    )
    control.reset()
    method = build_allocator(allocator, plant_vehicle, seed, allocator_options or {})
    allocate = method.allocate
    excited = None if excitation is None else Excited(method, excitation)
    run_seed = seed if seed is not None else int(np.random.SeedSequence().generate_state(1)[0])
    rng = np.random.default_rng(seed)
    plant = ConditionedPlant(plant_vehicle, world, dt, integrator, rng)

    steps = max(1, round(span / dt))
    times = np.arange(steps) * dt
    desired = case.trajectory.sample(times)
    q_d, q_d_dot = _references(view, *desired)
    true_weights = case.faults.at(times)
    n, m = plant_vehicle.dofs, plant_vehicle.thruster_count
    scale = plant_vehicle.force_scale
    effectiveness = plant_vehicle.effectiveness
    lower, upper = plant_vehicle.bounds
    reach = command_reach(dt, plant.thrusters)
    initial = case.initial_state
    angles = tuple(int(i) for i in view.angles)
    # the estimators' model, compiled on first use (never in the ideal harness)
    still = CompiledModel(believed, dt)
    seen_by = navigation(
        world,
        still.rhs,
        initial,
        dt,
        angles,
        run_seed,
        still.jacobian,
        tuning=TUNING.get(plant_vehicle.name),
        step=still.step,
        in_current=CompiledModel(believed, dt, current=True),
    )
    told = FaultKnowledge(
        knowledge,
        true_weights,
        _fault_model(believed, dt, seen_by),
        effectiveness,
        scale,
        dt,
        thrusters=plant.thrusters if plant.has_thruster_dynamics else None,
        bounds=(lower, upper),
    )

    states, seen = np.empty((steps, 2 * n)), np.empty((steps, 2 * n))
    velocity = np.empty((steps, n))
    demand, achieved = np.empty((steps, n)), np.empty((steps, n))
    thrust, delivered, known_weights = np.empty((steps, m)), np.empty((steps, m)), np.empty((steps, m))
    confidence, estimate = np.empty((steps, m)), np.empty((steps, m))
    feasible = np.empty(steps, dtype=bool)
    solve_time = np.empty(steps)
    status = np.empty(steps, dtype=object)
    current, current_seen = np.empty((steps, 2)), np.zeros((steps, 2))
    excitation_level = np.zeros(steps)
    state = initial
    for k in range(steps):
        states[k] = state
        seen[k] = observed = seen_by.seen(k, state)
        if seen_by.current is not None:
            current_seen[k] = seen_by.current
        reference = Reference(desired.eta[k], desired.eta_dot[k], desired.eta_ddot[k], q_d[k], q_d_dot[k])
        command = control.command(observed[:n], observed[n:], reference, dt)
        tau_bar = command.tau / scale
        known_weights[k], confidence[k], estimate[k] = told.weights(k), told.confidence, told.estimate
        if rate_box:
            motors = plant.motors
            box = np.maximum(motors - reach, lower), np.minimum(motors + reach, upper)
            allocation = allocate(tau_bar, known_weights[k], lower=box[0], upper=box[1])
        else:
            allocation = allocate(tau_bar, known_weights[k])
        if excited is not None:
            allocation = excited.excite(allocation, times[k])
            excitation_level[k] = allocation.excitation
        velocity[k], demand[k] = command.velocity, tau_bar
        achieved[k], thrust[k] = allocation.achieved, allocation.thrust
        feasible[k], status[k], solve_time[k] = allocation.feasible, allocation.status, allocation.solve_time
        if anti_windup and not allocation.feasible:
            control.hold()
        told.update(times[k], observed, allocation.thrust)
        seen_by.predict(scale * (effectiveness @ (known_weights[k] * allocation.thrust)))
        current[k] = plant.current[:2]
        state, delivered[k] = plant.step(state, allocation.thrust, true_weights[k])

    schema = Columns.of_vehicle(plant_vehicle)
    error = desired.eta - states[:, :n]
    error[:, view.angles] = wrap_angle(error[:, view.angles])
    positions = [schema.errors.index(c) for c in schema.position_errors]
    applied = delivered @ effectiveness.T
    columns: dict[str, np.ndarray] = {"t": times}
    columns.update(zip(schema.pose, states[:, :n].T, strict=True))
    columns.update(zip(schema.reference, desired.eta.T, strict=True))
    columns.update(zip(schema.velocity, states[:, n:].T, strict=True))
    columns.update(zip(schema.velocity_reference, q_d.T, strict=True))
    columns.update(zip(schema.velocity_command, velocity.T, strict=True))
    columns.update(zip(schema.errors, error.T, strict=True))
    inplane = len(positions) == 2  # Odin's hypot(e_x, e_y); the Euclidean norm over x, y, z in 6 DOF
    columns["e_pos"] = (
        np.hypot(*error[:, positions].T) if inplane else np.linalg.norm(error[:, positions], axis=1)
    )
    for kind, values in (("demand", demand), ("achieved", achieved), ("applied", applied)):
        columns.update(zip(schema.force(kind), values.T, strict=True))
    per_thruster = [("thrust", thrust), ("weight", true_weights), ("known_weight", known_weights)]
    if plant.has_thruster_dynamics:
        per_thruster.insert(1, ("delivered", delivered))
    for kind, values in per_thruster:
        columns.update(zip(schema.per_thruster(kind), values.T, strict=True))
    columns.update(feasible=feasible, status=status, solve_time=solve_time)
    if world.senses:
        columns.update(zip(schema.estimate, seen.T, strict=True))
    if seen_by.current is not None:
        columns.update(zip(schema.current_estimate, current_seen.T, strict=True))
    if world.has_water:
        columns.update(zip(schema.current, current.T, strict=True))
    if excited is not None:
        columns.update(excitation=excitation_level)
    if knowledge in ("estimated", "identified"):
        columns.update(zip(schema.per_thruster("w_hat"), estimate.T, strict=True))
        columns.update(zip(schema.per_thruster("confidence"), confidence.T, strict=True))
    frame = pd.DataFrame(columns)
    frame.attrs.update(
        scenario=case.name,
        vehicle=plant_vehicle.name,
        dofs=n,
        thrusters=m,
        controller=control.name,
        allocator=method.method,
        fault_knowledge=knowledge,
        conditions="ideal" if world.ideal else world.name,
        seed=seed,
        dt=dt,
        integrator=integrator,
        rate_box=rate_box,
        bounds=(lower.tolist(), upper.tolist()),
    )
    if knowledge in ("estimated", "identified"):
        frame.attrs.update(detections=told.detections)
    if excitation is not None:
        frame.attrs.update(excitation=excitation)
    return frame
