"""A discrete Extended Kalman Filter for [eta; nu] fusing asynchronous, delayed, partial and biased readings.

The filter knows the vehicle only as ``rhs(state, tau) -> state_dot`` (state = [eta; nu], 2 dofs), so
Odin's Eq. 1 (``plant.dynamics.rhs``) and a 6-DOF Fossen model plug in alike. Readings are
:class:`plant.sensors.Measurement`: a few components of the state (by index), the sensor's stated noise
and the time the reading was valid, from sensors of different rates and latencies.

Method (Fossen 2011, *Handbook of Marine Craft Hydrodynamics and Motion Control*, Sec. 11.3, the
discrete-time EKF; Simon 2006, *Optimal State Estimation*, Ch. 13):

* **State**: x = [eta; nu; theta; b], where b holds one bias per (sensor, component) listed in
  ``ObserverSettings.biases`` (a gyro's rate bias, say), modelled as a random walk b' = w_b with
  intensity ``bias_walk`` (Farrell 2008, *Aided Navigation*, Sec. 4.9: bias states augmenting an
  aided-INS filter). A sensor with bias reads z = x_i + b_j + noise; the bias is observable because
  another reading (the attitude, say) ties x_i down. theta holds the model's own slowly varying
  parameters, if any (``parameter_walk``, one intensity each; none by default): an ocean current, say,
  which the model takes as a third block of its state, ``rhs([eta; nu; theta], tau) -> [eta; nu]'``,
  and which is a random walk theta' = w_theta for the filter (estimating unknown, slowly varying model
  parameters by augmenting the state: Simon 2006, Ch. 13; Fossen 2011, Ch. 11, carries slowly varying
  environmental forces as a bias state the same way). Both start at zero.
* **Predict** once per control step dt with the input tau_k held: [eta; nu]_{k+1|k} = RK4(rhs(., tau_k),
  [eta; nu]_{k|k}, dt) with theta held, theta and b unchanged; P_{k+1|k} = Phi P_{k|k} Phi^T + Q dt
  with Phi = I + A dt + (A dt)^2 / 2, the second-order truncation of expm(A dt) (Fossen's Phi = I + A h
  is its first-order one), A = d rhs / d x at x_{k|k} (supplied or by central differences; with its
  columns for theta) and zero rows for theta and b.
* **Correct** when a reading arrives: H selects its components (plus the bias where it has one);
  K = P H^T S^-1 with S = H P H^T + R, R = diag(std^2) from the reading itself (the sensor's stated
  noise); x += K nu, P = (I - K H) P (I - K H)^T + K R K^T (the Joseph form, Simon 2006, Ch. 5, which
  keeps P symmetric positive definite). Innovations of the ``angles`` components are wrapped to
  [-pi, pi).
* **Gating** (outliers): a reading whose normalised innovation squared d^2 = nu^T S^-1 nu exceeds the
  chi-square quantile ``chi2.ppf(gate, len(nu))`` is rejected (Bar-Shalom, Li & Kirubarajan 2001,
  *Estimation with Applications to Tracking and Navigation*, Sec. 5.4 and 11.2; ``gate = 0.9999``
  rejects one good reading in 10^4 and a 10-sigma outlier of one component almost surely). An outlier
  is isolated while a model error (a thruster fault the model does not know yet) persists, so after
  ``max_rejections`` consecutive rejections of one sensor its next reading is accepted: with the
  default 1, a reading is only rejected if the sensor's previous one was accepted. A persistent
  discrepancy is then fused at half the rate instead of being locked out (with 5, the fault estimator's
  test in ``tests/test_estimation_faults.py`` flagged a healthy thruster after a real fault), and two
  outliers in a row, probability outlier^2, let one through. The decision on a reading is made
  once, when it first reaches the filter, and kept when the history is re-run. Dropouts need nothing:
  a missing reading is simply not there, and the filter predicts through the gap.
* **Delay**: a reading is stamped with the time it was valid, t_j = t_k - d. The filter keeps, for the
  last d_max / dt steps, the prior (x_{i|i-1}, P_{i|i-1}), the input tau_i and the readings applied at
  step i. A late reading is filed under its step j, and the filter is recomputed from step j's prior:
  correct with everything filed at j, predict with tau_j, and so on to the present. This is the
  "recalculation" solution to delayed measurements (Simon 2006, Ch. 10; Larsen, Andersen, Ravn &
  Poulsen, IEEE CDC 1998), at the cost of d / dt predictions per late reading, and it stays right when
  readings of different delays arrive out of order. The mean is re-run through the model exactly; the
  covariance is re-run with each step's Phi as it was first computed (at the estimate the filter had
  then), not re-linearised: our economy, since the Jacobian costs 4 n model calls by central
  differences against RK4's 4, and readings arrive late at almost every step of a sensor suite. With
  ``relinearise=True`` the result is exactly the estimate a filter would have had, had the reading
  arrived on time (gating aside); without, it differs from it by 7e-6 at the most on Odin's open-loop
  test run (``tests/test_estimation_observer.py``), against errors of millimetres.

Process noise is continuous white noise on each state derivative, Q = diag(q_eta^2, q_nu^2, q_b^2),
with ``position_noise`` (q_eta) and ``acceleration_noise`` (q_nu) per DOF in :class:`ObserverSettings`.
q_nu is the uncertainty of the model's acceleration: unmodelled forces (currents, tether), model errors
and thruster faults the model does not yet know. It sets how fast the velocity estimate follows a force
the model does not predict, so it is a bandwidth choice: small trusts the model, large trusts the
sensors. q_eta covers only the numerical error of the exact kinematics eta' = J(eta) nu and is kept
small. The filter has no default noise, because no value fits every vehicle: the per-vehicle tuning is
recorded in ``closedloop.navigation`` (``TUNING``).
"""

from __future__ import annotations

import importlib.util
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from plant.integrators import rk4_step
from plant.sensors import Measurement

Rhs = Callable[[np.ndarray, np.ndarray], np.ndarray]
Jacobian = Callable[[np.ndarray, np.ndarray], np.ndarray]
Step = Callable[[np.ndarray, np.ndarray], np.ndarray]


def _per_entry(name: str, values: tuple[float, ...], count: int, *, positive: bool, what: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape != (count,) or not np.all(np.isfinite(array)):
        raise ValueError(
            f"ObserverSettings.{name} must be {count} finite values (one per {what}), got {values!r}"
        )
    if np.any(array <= 0.0) if positive else np.any(array < 0.0):
        kind = "positive" if positive else "non-negative"
        raise ValueError(f"ObserverSettings.{name} must be {kind}, got {values!r}")
    return array


@dataclass(frozen=True)
class ObserverSettings:
    """Configuration of :class:`ExtendedKalmanFilter`; noise values are one per DOF, or one per bias.

    Attributes
    ----------
    acceleration_noise : tuple of float
        q_nu, the intensity of the white noise on nu' (units of nu per sqrt(s)): Q_nu = q_nu^2 dt per step.
    position_noise : tuple of float
        q_eta, the same on eta' (units of eta per sqrt(s)).
    initial_position_std, initial_velocity_std : tuple of float
        sqrt of the diagonal of P_0.
    dt : float
        The prediction (control) period, s.
    max_delay : float
        The longest reading delay the filter accepts, s (a multiple of dt): the depth of its history.
    angles : tuple of int
        Indices of eta that are angles (their innovations are wrapped), e.g. (2,) for Odin's psi.
    biases : tuple of (str, int)
        The estimated biases: (sensor name, state index) whose readings carry one.
    bias_walk, initial_bias_std : tuple of float
        Per bias: the random-walk intensity q_b (units per sqrt(s)) and sqrt of its P_0 entry.
    parameter_walk, initial_parameter_std : tuple of float
        Per model parameter theta_j (module docstring; none by default): the random-walk intensity
        (units per sqrt(s)) and sqrt of its P_0 entry. With parameters, ``rhs``, ``jacobian`` and
        ``step`` take [eta; nu; theta].
    gate : float
        Probability of the chi-square innovation gate, in (0, 1]; 1 accepts every reading.
    max_rejections : int
        Consecutive rejections of one sensor after which its next reading is accepted.
    relinearise : bool
        Re-evaluate the Jacobian when the history is re-run for a late reading (exact, dearer); by
        default each step's Phi is kept as first computed (module docstring).
    """

    acceleration_noise: tuple[float, ...]
    position_noise: tuple[float, ...]
    initial_position_std: tuple[float, ...]
    initial_velocity_std: tuple[float, ...]
    dt: float = 0.01
    max_delay: float = 0.0
    angles: tuple[int, ...] = ()
    biases: tuple[tuple[str, int], ...] = ()
    bias_walk: tuple[float, ...] = ()
    initial_bias_std: tuple[float, ...] = ()
    parameter_walk: tuple[float, ...] = ()
    initial_parameter_std: tuple[float, ...] = ()
    gate: float = 0.9999
    max_rejections: int = 1
    relinearise: bool = False

    @property
    def dofs(self) -> int:
        return len(self.acceleration_noise)

    @property
    def parameters(self) -> int:
        """The number of model parameters theta estimated (0 by default)."""
        return len(self.parameter_walk)

    @property
    def history(self) -> int:
        """The number of past steps kept for late readings, max_delay / dt."""
        return round(self.max_delay / self.dt)

    def __post_init__(self) -> None:
        dofs = self.dofs
        if dofs == 0:
            raise ValueError("ObserverSettings.acceleration_noise needs one value per DOF, got none")
        for name in ("initial_position_std", "initial_velocity_std"):
            _per_entry(name, getattr(self, name), dofs, positive=True, what="DOF")
        for name in ("acceleration_noise", "position_noise"):
            _per_entry(name, getattr(self, name), dofs, positive=False, what="DOF")
        if not (np.isfinite(self.dt) and self.dt > 0.0):
            raise ValueError(f"ObserverSettings.dt must be positive, got {self.dt!r}")
        if not (np.isfinite(self.max_delay) and self.max_delay >= 0.0):
            raise ValueError(f"ObserverSettings.max_delay must be non-negative, got {self.max_delay!r}")
        if abs(self.history * self.dt - self.max_delay) > 1e-9 * max(self.dt, self.max_delay):
            raise ValueError(
                f"max_delay = {self.max_delay!r} s must be a whole multiple of dt = {self.dt!r} s"
            )
        if any(not 0 <= i < dofs for i in self.angles) or len(set(self.angles)) != len(self.angles):
            raise ValueError(f"angles must be distinct indices of eta in [0, {dofs}), got {self.angles!r}")
        if len(set(self.biases)) != len(self.biases) or any(not 0 <= i < 2 * dofs for _, i in self.biases):
            raise ValueError(
                f"biases must be distinct (sensor, state index < {2 * dofs}), got {self.biases!r}"
            )
        _per_entry("bias_walk", self.bias_walk, len(self.biases), positive=False, what="bias")
        _per_entry("initial_bias_std", self.initial_bias_std, len(self.biases), positive=True, what="bias")
        _per_entry("parameter_walk", self.parameter_walk, self.parameters, positive=False, what="parameter")
        _per_entry(
            "initial_parameter_std",
            self.initial_parameter_std,
            self.parameters,
            positive=True,
            what="parameter",
        )
        if not 0.0 < self.gate <= 1.0:
            raise ValueError(f"ObserverSettings.gate must lie in (0, 1], got {self.gate!r}")
        if self.max_rejections < 1:
            raise ValueError(f"ObserverSettings.max_rejections must be >= 1, got {self.max_rejections!r}")


@dataclass(frozen=True, eq=False)
class StateEstimate:
    """The filter's estimate at ``time``: ``state`` = [eta; nu] (n,), its covariance (n, n), the biases and
    the model parameters theta (empty without)."""

    time: float
    state: np.ndarray
    covariance: np.ndarray
    bias: np.ndarray
    parameters: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def eta(self) -> np.ndarray:
        return self.state[: self.state.size // 2]

    @property
    def nu(self) -> np.ndarray:
        return self.state[self.state.size // 2 :]

    @property
    def std(self) -> np.ndarray:
        """sqrt(diag(P)) of [eta; nu]: one standard deviation per state."""
        return np.sqrt(np.diag(self.covariance))


@dataclass
class _Reading:
    """A reading filed in the history, its R = diag(``variance``), and the gate's decision once it has
    been taken."""

    measurement: Measurement
    variance: np.ndarray
    accepted: bool | None = None


@dataclass
class _Step:
    """What the filter remembers of one past step i, for re-propagation after a late reading."""

    prior: tuple[np.ndarray, np.ndarray]
    readings: list[_Reading] = field(default_factory=list)
    tau: np.ndarray | None = None
    transition: np.ndarray | None = None


def numerical_jacobian(rhs: Rhs, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """A = d rhs / d state at (state, tau) by central differences, step 1e-6 max(1, |x_j|); one column
    per component of ``state``, one row per component of rhs."""
    columns = []
    for j in range(state.size):
        h = 1e-6 * max(1.0, abs(state[j]))
        up, down = state.copy(), state.copy()
        up[j] += h
        down[j] -= h
        columns.append((rhs(up, tau) - rhs(down, tau)) / (2.0 * h))
    return np.column_stack(columns)


class ExtendedKalmanFilter:
    """The EKF of the module docstring; it holds the filter state, advanced by the control loop.

    Per control step k: ``correct(readings)`` with whatever arrived at t_k (possibly nothing, possibly
    late), give the estimate to the controller, then ``predict(tau_k)`` with the force applied over
    [t_k, t_k + dt).

    Parameters
    ----------
    rhs : callable
        ``rhs(state, tau) -> state_dot``, numpy (n,), (k,) -> (n,), n = 2 * settings.dofs; with model
        parameters, state = [eta; nu; theta] (n + settings.parameters,) and the result still (n,).
    settings : ObserverSettings
        Noise, history depth, angle indices, biases and the gate.
    initial_state : array (n,)
        [eta; nu]_{0|-1}, the estimate at t = 0 before any reading; the biases start at 0.
    jacobian : callable, optional
        ``jacobian(state, tau) -> A`` (n, n + parameters) = d rhs / d state; central differences if
        omitted.
    step : callable, optional
        ``step(state, tau) -> state`` after ``settings.dt``: the RK4 step of ``rhs``, compiled, say
        (``closedloop.compiled``); RK4 over ``rhs`` if omitted. It must be that step: it is a speed
        option, not a different model.
    """

    def __init__(
        self,
        rhs: Rhs,
        settings: ObserverSettings,
        initial_state: np.ndarray,
        *,
        jacobian: Jacobian | None = None,
        step: Step | None = None,
    ) -> None:
        n = 2 * settings.dofs
        x0 = np.array(initial_state, dtype=float)
        if x0.shape != (n,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"initial_state must be {n} finite values ([eta; nu]), got {initial_state!r}")
        self._n = n
        self._model = n + settings.parameters  # [eta; nu; theta]: what rhs, jacobian and step take
        self._jacobian = jacobian if jacobian is not None else lambda x, tau: numerical_jacobian(rhs, x, tau)
        self.settings = settings
        self._dt = settings.dt
        if step is not None:
            self._model_step = step
        elif settings.parameters == 0:
            self._model_step = lambda x, tau: rk4_step(lambda state: rhs(state, tau), x, self._dt)
        else:
            self._model_step = lambda x, tau: rk4_step(
                lambda state: rhs(np.concatenate([state, x[n:]]), tau), x[:n], self._dt
            )
        self._process = (
            np.concatenate(
                [
                    np.square(settings.position_noise),
                    np.square(settings.acceleration_noise),
                    np.square(settings.parameter_walk),
                    np.square(settings.bias_walk),
                ]
            )
            * self._dt
        )
        self._angles = set(settings.angles)
        self._bias_column = {key: self._model + j for j, key in enumerate(settings.biases)}
        self._rejections: dict[str, int] = {}
        self._thresholds: dict[int, float] = {}
        x0 = np.concatenate([x0, np.zeros(settings.parameters + len(settings.biases))])
        p0 = np.diag(
            np.square(
                np.concatenate(
                    [
                        settings.initial_position_std,
                        settings.initial_velocity_std,
                        settings.initial_parameter_std,
                        settings.initial_bias_std,
                    ]
                )
            )
        )
        self._identity = np.eye(x0.size)
        self._selections: dict[tuple[str, tuple[int, ...]], tuple[Any, ...]] = {}
        self._step = 0
        self._history: deque[_Step] = deque([_Step((x0, p0))], maxlen=settings.history + 1)
        self._x, self._p = x0, p0

    @property
    def time(self) -> float:
        """t_k = k dt, the time of the current estimate."""
        return self._step * self._dt

    @property
    def estimate(self) -> StateEstimate:
        """x_{k|k} and P_{k|k} given every reading processed so far.

        Its arrays are read-only views: the filter never writes into an x or P it has made (every
        predict and correct makes new ones), so an estimate keeps its values."""
        n, m = self._n, self._model
        state, covariance = self._x[:n], self._p[:n, :n]
        bias, parameters = self._x[m:], self._x[n:m]
        for array in (state, covariance, bias, parameters):
            array.setflags(write=False)
        return StateEstimate(self.time, state, covariance, bias, parameters)

    @property
    def rejections(self) -> dict[str, int]:
        """Per sensor, the number of its readings the gate has rejected in a row so far."""
        return dict(self._rejections)

    def correct(self, measurements: Iterable[Measurement]) -> StateEstimate:
        """Fuse the ``measurements`` arriving now (each stamped at its sampling time) into x_{k|k}."""
        readings = list(measurements)
        steps = [self._index(measurement) for measurement in readings]  # all checked before any is used
        for j, measurement in zip(steps, readings, strict=True):
            filed = _Reading(measurement, np.square(measurement.std))
            self._history[j - self._step - 1].readings.append(filed)
        if steps:
            self._recompute(min(steps))
        return self.estimate

    def predict(self, tau: np.ndarray) -> StateEstimate:
        """Advance to t_{k+1} under the generalised force ``tau`` held over [t_k, t_k + dt)."""
        force = np.array(tau, dtype=float)
        step = self._history[-1]
        step.tau, step.transition = force, self._transition(self._x, force)
        self._x, self._p = self._propagate(self._x, self._p, force, step.transition)
        self._step += 1
        self._history.append(_Step((self._x, self._p)))
        return self.estimate

    def _index(self, measurement: Measurement) -> int:
        """The step a reading belongs to, after checking its indices and that the history holds it."""
        if max(measurement.indices) >= self._n:
            raise ValueError(
                f"measurement indices {measurement.indices} must be < {self._n} (the state [eta; nu])"
            )
        j = round(measurement.time / self._dt)
        if abs(j * self._dt - measurement.time) > 1e-6 * self._dt:
            raise ValueError(
                f"measurement time {measurement.time!r} s is not on the dt = {self._dt!r} s grid"
            )
        if j > self._step:
            raise ValueError(f"measurement time {measurement.time!r} s is after the filter's {self.time!r} s")
        if j < self._step - len(self._history) + 1:
            raise ValueError(
                f"measurement time {measurement.time!r} s is older than max_delay = "
                f"{self.settings.max_delay!r} s before {self.time!r} s"
            )
        return j

    def _recompute(self, first: int) -> None:
        """Re-run the filter from step ``first``'s prior to now (the recalculation method)."""
        history = self._history
        start = len(history) + first - self._step - 1
        x, p = history[start].prior
        for i in range(start, len(history)):
            step = history[i]
            if i > start:
                step.prior = (x, p)
            for reading in step.readings:
                x, p = self._update(x, p, reading)
            if step.tau is not None and step.transition is not None:
                if self.settings.relinearise:
                    step.transition = self._transition(x, step.tau)
                x, p = self._propagate(x, p, step.tau, step.transition)
        self._x, self._p = x, p

    def _transition(self, x: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Phi = I + A dt + (A dt)^2 / 2 with A = d rhs / d x at x (zero rows for theta and b)."""
        n, m = self._n, self._model
        a = np.zeros((x.size, x.size))
        a[:n, :m] = self._jacobian(x[:m], tau) * self._dt
        return self._identity + a + 0.5 * (a @ a)

    def _propagate(
        self, x: np.ndarray, p: np.ndarray, tau: np.ndarray, phi: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        x_next = x.copy()
        x_next[: self._n] = self._model_step(x[: self._model], tau)
        return x_next, _propagated_covariance(phi, p, self._process)

    def _update(self, x: np.ndarray, p: np.ndarray, reading: _Reading) -> tuple[np.ndarray, np.ndarray]:
        measurement = reading.measurement
        h, wrapped = self._selection(measurement.sensor, measurement.indices)
        x_next, p_next, distance = _corrected(x, p, h, measurement.values, reading.variance, wrapped)
        if reading.accepted is None:
            reading.accepted = self._gate(measurement.sensor, distance, reading.variance.size)
        return (x_next, p_next) if reading.accepted else (x, p)

    def _selection(self, sensor: str, indices: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """H of a reading of ``indices`` by ``sensor`` (its components plus their biases) and which of
        its rows are angles; built once per (sensor, indices)."""
        key = (sensor, indices)
        if key not in self._selections:
            rows = np.arange(len(indices))
            h = np.zeros((len(indices), self._identity.shape[0]))
            h[rows, np.array(indices)] = 1.0
            for row, i in enumerate(indices):
                column = self._bias_column.get((sensor, i))
                if column is not None:
                    h[row, column] = 1.0
            self._selections[key] = (h, np.array([i in self._angles for i in indices]))
        return self._selections[key]

    def _gate(self, sensor: str, distance: float, size: int) -> bool:
        """The chi-square gate of the module docstring on d^2 = ``distance`` of a reading of ``size``
        components, with its lock-out guard; counts rejections."""
        if self.settings.gate >= 1.0:
            return True
        if size not in self._thresholds:
            from scipy.stats import chi2  # imported when a gate is first needed: scipy.stats takes ~1 s

            self._thresholds[size] = float(chi2.ppf(self.settings.gate, size))
        rejected = self._rejections.get(sensor, 0)
        if distance <= self._thresholds[size] or rejected >= self.settings.max_rejections:
            self._rejections[sensor] = 0
            return True
        self._rejections[sensor] = rejected + 1
        return False


# -- the numeric cores of predict and correct: plain numpy, compiled by numba when it is installed ----------


def _propagated_covariance(phi: np.ndarray, p: np.ndarray, process: np.ndarray) -> np.ndarray:
    """P_{k+1|k} = Phi P Phi^T + Q dt, symmetrised (module docstring)."""
    following = np.dot(np.dot(phi, p), np.ascontiguousarray(phi.T))
    for i in range(process.size):
        following[i, i] += process[i]
    return 0.5 * (following + following.T)


def _corrected(
    x: np.ndarray, p: np.ndarray, h: np.ndarray, values: np.ndarray, variance: np.ndarray, wrapped: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    """(x, P) after fusing one reading (the Joseph form of the module docstring) and its d^2 = nu^T S^-1 nu
    for the gate; ``wrapped`` marks the angle rows, whose innovations are wrapped to [-pi, pi)."""
    innovation = values - np.dot(h, x)
    for i in range(innovation.size):
        if wrapped[i]:
            innovation[i] = (innovation[i] + np.pi) % (2.0 * np.pi) - np.pi
    ph = np.dot(p, np.ascontiguousarray(h.T))
    s = np.dot(h, ph)
    for i in range(variance.size):
        s[i, i] += variance[i]
    inverse = np.linalg.inv(s)  # one factorisation for the gate and the gain (S is 1 x 1 to 6 x 6)
    distance = float(np.dot(innovation, np.dot(inverse, innovation)))
    gain = np.dot(ph, inverse)
    joseph = np.eye(x.size) - np.dot(gain, h)
    following = np.dot(np.dot(joseph, p), np.ascontiguousarray(joseph.T)) + np.dot(
        gain * variance, np.ascontiguousarray(gain.T)
    )
    return x + np.dot(gain, innovation), 0.5 * (following + following.T), distance


if importlib.util.find_spec("numba") is not None:  # the optional extra: the same arithmetic, compiled
    import numba

    _propagated_covariance = numba.njit(cache=True)(_propagated_covariance)
    _corrected = numba.njit(cache=True)(_corrected)
