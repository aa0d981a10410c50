"""What the controller sees of the state: the truth in the ideal harness, an EKF's estimate otherwise.

Per control step k the loop calls ``seen = navigation.seen(k, true_state)`` before the controller and
``navigation.predict(tau)`` after the allocation, with the generalised force the controller *believes*
it applies, tau = force_scale * B diag(w_known) T (the observer cannot know a fault it has not been
told). :class:`TrueState` returns the true state itself (not a copy): the ideal harness, bit for bit.
:class:`Observed` samples the true state with the conditions' seeded sensor suite (``plant.sensors``:
each sensor at its own rate and delay, with noise, bias, dropouts and outliers) and runs the EKF of
``estimation.observer`` on the controller's model; the controller only ever gets the filter's x_{k|k}.

What the filter is told: each reading's noise is the sensor's stated (datasheet) noise, carried by the
reading; each biased sensor component (a gyro's rate) gets a bias state with the sensor's stated
turn-on spread and random walk; readings are gated at chi-square probability 0.9999
(``estimation.observer``). The filter starts from one fix of the initial state drawn with, per
component, the smallest noise of the sensors that read it (or :attr:`Tuning.unmeasured_std` where no
sensor does, e.g. the velocities under motion capture), with P_0 = (3 sigma)^2. An unmeasured velocity
starts within 1 cm/s: a run starts from a known steady motion (at rest, or at its commanded speed; our
choice). With 5 cm/s the filter's first second of convergence looked like a thruster loss to the fault
estimator (false alarms at 0.6 s on 1 of 5 seeds of ``tests/test_conditions.py``'s straight run).

**Current.** The filter estimates the horizontal water current V_c = (V_x, V_y) (inertial, m/s) as two
model parameters of ``estimation.observer`` (random walks V_c' = w_c): its model is the controller's
model in that current, through the relative velocity (``closedloop.compiled``,
:meth:`plant.vehicles.Vehicle.rhs` with a :class:`plant.environment.Water`), the same structure as the
plant's. The DVL measures velocity over ground and the thrust model predicts the velocity through the
water, so their difference is the current: observable with DVL and thrust model, and more weakly from
the position fixes alone. Without it the filter read the thrust holding the vehicle against a current as
an acceleration it never saw, and its velocity and position estimates were biased by it (``harbour``,
Heavy, station keeping, linf, seed 1, last 20 s: 211 cm of position error against 9.6 cm in still water
with the same sensors). The current is estimated only where a sensor reads velocity over ground (a DVL:
``harbour``), from zero with a standard deviation of :attr:`Tuning.current_std`. Without one
(``lab-tank``'s motion capture) a current would be told apart from an unmodelled force only through the
model, and it soaked up the model's errors: on Odin's lab-tank straight runs of
``tests/test_conditions.py`` it absorbed the quadratic drag mismatch (at 0.8 m/s two of the four
thrusters flagged instead of all four, and the dead-thruster run failed its test); so there the filter
keeps the still-water model (our choice).

Per-vehicle tuning (:data:`TUNING`, the record of what was chosen for whom, and why):

``odin``
    q_nu = 0.02 m/s^2 per sqrt(s) in surge and sway, 0.03 rad/s^2 per sqrt(s) in yaw; q_eta = 1 mm per
    sqrt(s): the estimation package's scan for Odin in a lab tank (``estimation.observer``'s tests:
    white forces of 3.75 N and 0.24 N m per sqrt(Hz) on Odin's 187 kg / 21 kg m^2 model). A scan on the
    presets (circle, linf, 20 s, seeds 1-2, errors over t >= 5 s; script not committed) shows the
    trade-off: under ``lab-tank``, where no sensor reads velocity, surge-velocity error 5.5, 10.9, 18.1
    and 29.9 mm/s for q_nu = 0.02, 0.05, 0.1, 0.2 m/s^2 per sqrt(s); under ``harbour``, whose current the
    model does not know, 50, 28, 25 and 24 mm/s, and the RMS position error over t >= 10 s 0.21, 0.16,
    0.15, 0.15 m. We keep 0.02, the lab tank's best, and leave the harbour's current to a current
    estimate the filter does not have.
``bluerov2-heavy``
    q_nu = 0.05 m/s^2 per sqrt(s) on the linear and 0.1 rad/s^2 per sqrt(s) on the angular axes, q_eta =
    1 mm per sqrt(s). The Heavy is some fifteen times lighter than Odin (11.5 kg plus added mass), so
    the same unmodelled force (a tether, the plant's quadratic drag against the observer's linear model)
    is a larger acceleration: our choice, scaled from Odin's by the ratio of thrust per mass and checked
    in ``tests/test_navigation.py`` (the error bounds measured there).

Both vehicles: the current's random walk q_c = 0.01 m/s per sqrt(s), about the driving intensity of the
``harbour`` preset's Gauss-Markov current (sigma sqrt(2 / T_c) = 0.05 sqrt(2 / 60) = 0.009), and an
initial standard deviation of 0.5 m/s (a harbour's tidal current, unknown at the start): our choice; the
current is the water's, not the vehicle's. Measured on the Heavy holding station with the harbour
sensors in a constant 0.3 m/s current and the plant's drag as the model's (``tests/test_navigation.py``):
the estimate is within 3 cm/s of the truth from 10 s on. Under ``harbour`` itself, whose drag is
quadratic while the model's is linear, the filter finds the current that makes the linear model's drag
right, U_ref (V_c / U_ref)^2 for a reference speed U_ref, about 0.2 m/s for the true 0.3 (our
measurement: 0.11-0.14 m/s off at the end, seeds 0-4): the velocity over ground stays right, which is what the
controller needs.

Which record applies: ``navigation(..., tuning=...)``; by default the one of the vehicle with that many
DOF (3: Odin, 6: the Heavy).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np

from closedloop.compiled import CompiledModel
from closedloop.conditions import Conditions
from estimation import ExtendedKalmanFilter, ObserverSettings
from plant.sensors import SensorSuite
from plant.vehicles.base import POSES, VELOCITIES

Rhs = Callable[[np.ndarray, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Tuning:
    """The observer's process noise for one vehicle (module docstring).

    Attributes
    ----------
    acceleration_noise : tuple of float
        q_nu for (linear, angular) axes, units of nu per sqrt(s).
    position_noise : tuple of float
        q_eta for (position, attitude), units of eta per sqrt(s).
    unmeasured_std : tuple of float
        The initial standard deviation of a component no sensor reads: (position, attitude, linear
        velocity, angular velocity).
    current_walk : float
        q_c, the random-walk intensity of each component of the estimated current, m/s per sqrt(s).
    current_std : float
        The current's initial standard deviation (it starts at zero), m/s.
    """

    acceleration_noise: tuple[float, float]
    position_noise: tuple[float, float] = (1e-3, 1e-3)
    unmeasured_std: tuple[float, float, float, float] = (0.1, 0.05, 0.01, 0.01)
    current_walk: float = 0.01
    current_std: float = 0.5


#: The per-vehicle tuning record (module docstring), keyed by vehicle name.
TUNING: dict[str, Tuning] = {
    "odin": Tuning(acceleration_noise=(0.02, 0.03)),
    "bluerov2-heavy": Tuning(acceleration_noise=(0.05, 0.1)),
}
#: The default record by number of DOF.
_BY_DOFS = {3: "odin", 6: "bluerov2-heavy"}


class Navigation(Protocol):
    """The interface of the loop to what the controller knows of the state."""

    def seen(self, step: int, state: np.ndarray) -> np.ndarray:
        """The state [eta; nu] the controller runs on at step k, given the true ``state``."""
        ...

    def predict(self, tau: np.ndarray) -> None:
        """Advance over [t_k, t_k + dt) under the force the controller believes it applies."""
        ...

    @property
    def current(self) -> np.ndarray | None:
        """The estimated current (V_x, V_y) [m/s, inertial] at the last :meth:`seen`; None: not estimated."""
        ...


class TrueState:
    """The paper's harness: the controller reads the true state."""

    def seen(self, step: int, state: np.ndarray) -> np.ndarray:
        return state

    def predict(self, tau: np.ndarray) -> None:
        return None

    @property
    def current(self) -> np.ndarray | None:
        return None


class Observed:
    """The conditions' seeded sensor suite and an EKF on the controller's model (module docstring).

    Parameters
    ----------
    conditions : Conditions
        Its ``sensors`` are used.
    rhs : callable
        The controller's model ``rhs(state, tau) -> state_dot``, state [eta; nu], in still water.
    initial : array
        The true initial state; the filter starts from one noisy fix of it.
    dt : float
        The control step.
    angles : tuple of int
        The indices of eta that are angles.
    seed : int or None
        Seeds the sensors and the initial fix; ``None`` is unseeded.
    jacobian : callable, optional
        d rhs / d state (the EKF's A); central differences if omitted.
    tuning : Tuning, optional
        The vehicle's record of :data:`TUNING`; by default the one with this many DOF.
    step : callable, optional
        ``step(state, tau)``: the RK4 step of ``rhs`` over ``dt``, compiled (``closedloop.compiled``);
        RK4 over ``rhs`` if omitted.
    in_current : CompiledModel, optional
        The same model in a current (``CompiledModel(..., current=True)``): with it, and a sensor that
        reads velocity over ground (u or v: a DVL), the filter estimates the current (module docstring)
        and runs on this model; otherwise on ``rhs`` in still water.
    """

    def __init__(
        self,
        conditions: Conditions,
        rhs: Rhs,
        initial: np.ndarray,
        dt: float,
        angles: tuple[int, ...],
        seed: int | None,
        jacobian: Rhs | None = None,
        tuning: Tuning | None = None,
        step: Rhs | None = None,
        in_current: CompiledModel | None = None,
    ) -> None:
        dofs = initial.size // 2
        if dofs not in POSES:
            raise ValueError(f"the state must have 6 or 12 components (3 or 6 DOF), got {initial.size}")
        names = POSES[dofs] + VELOCITIES[dofs]
        chosen = tuning if tuning is not None else TUNING[_BY_DOFS[dofs]]
        sensor_seed, fix_seed = np.random.SeedSequence(seed).spawn(2)
        self.sensors = SensorSuite(conditions.sensors, names, dt, sensor_seed)
        angular = np.isin(np.arange(dofs), angles)
        kind = np.concatenate([np.where(angular, 1, 0), np.where(angular, 3, 2)])
        start_std = np.array([chosen.unmeasured_std[k] for k in kind])
        biases, walks, spreads = [], [], []
        for sensor in self.sensors.sensors:
            for j, component in enumerate(sensor.measures):
                if component not in names:
                    continue
                i = names.index(component)
                start_std[i] = min(start_std[i], sensor.noise[j])
                spread = sensor.bias_std[j] if sensor.bias_std else 0.0
                walk = sensor.bias_walk[j] if sensor.bias_walk else 0.0
                if spread > 0.0 or walk > 0.0:
                    biases.append((sensor.name, i))
                    walks.append(walk)
                    spreads.append(max(spread, walk * np.sqrt(dt)))
        settings = ObserverSettings(
            acceleration_noise=tuple(np.where(angular, *chosen.acceleration_noise[::-1])),
            position_noise=tuple(np.where(angular, *chosen.position_noise[::-1])),
            initial_position_std=tuple(3.0 * start_std[:dofs]),
            initial_velocity_std=tuple(3.0 * start_std[dofs:]),
            dt=dt,
            max_delay=self.sensors.max_delay,
            angles=angles,
            biases=tuple(biases),
            bias_walk=tuple(walks),
            initial_bias_std=tuple(spreads),
        )
        over_ground = any(c in ("u", "v") for s in self.sensors.sensors for c in s.measures)
        if in_current is not None and over_ground:
            rhs, jacobian, step = in_current.rhs, in_current.jacobian, in_current.step
            settings = replace(
                settings,
                parameter_walk=(chosen.current_walk,) * 2,
                initial_parameter_std=(chosen.current_std,) * 2,
            )
        fix = np.random.default_rng(fix_seed).standard_normal(2 * dofs)
        self._current: np.ndarray | None = None
        self.filter = ExtendedKalmanFilter(
            rhs, settings, initial + start_std * fix, jacobian=jacobian, step=step
        )

    def seen(self, step: int, state: np.ndarray) -> np.ndarray:
        estimate = self.filter.correct(self.sensors.readings(step, state))
        if estimate.parameters.size:
            self._current = np.array(estimate.parameters)
        return np.array(estimate.state)

    def predict(self, tau: np.ndarray) -> None:
        self.filter.predict(tau)

    @property
    def current(self) -> np.ndarray | None:
        return self._current


def navigation(
    conditions: Conditions,
    rhs: Rhs,
    initial: np.ndarray,
    dt: float,
    angles: tuple[int, ...],
    seed: int | None,
    jacobian: Rhs | None = None,
    *,
    tuning: Tuning | None = None,
    step: Rhs | None = None,
    in_current: CompiledModel | None = None,
) -> Navigation:
    """:class:`TrueState` if ``conditions`` sense nothing, else :class:`Observed` (same arguments)."""
    if not conditions.senses:
        return TrueState()
    return Observed(conditions, rhs, initial, dt, angles, seed, jacobian, tuning, step, in_current)
