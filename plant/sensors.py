"""Simulated navigation sensors as a suite: each with its own rate, delay, noise, bias, dropouts and outliers.

A :class:`Sensor` is data: which components of the true state [eta; nu] it reads (by name: ``x, y, z,
phi, theta, psi`` of the pose, ``u, v, w, p, q, r`` of the body velocity), its white noise (one standard
deviation per component), its sampling ``period`` and ``delay`` (s), an optional bias (a constant
turn-on value drawn once with ``bias_std``, plus a random walk of intensity ``bias_walk`` per sqrt(s),
the rate-random-walk of a gyro's bias), and the probabilities that a sample is lost (``dropout``) or
comes back as an outlier (``outlier``: the noise is drawn ``outlier_scale`` times wider).

A :class:`SensorSuite` steps a tuple of sensors with the plant. Per control step k it samples every
sensor whose period falls on k, and returns the readings whose delay has run out, so readings arrive
asynchronously, each at its own rate and latency. A :class:`Measurement` carries the time at which it
was VALID (the sampling instant), not the time it arrived: that is what an observer needs to place it
in the past (``estimation.observer``), plus the indices of the state it reads and the noise the sensor
states (its datasheet figure), which the observer takes as R. Components a vehicle does not have are
dropped (Odin has no z, roll or pitch: an AHRS on Odin reads psi and r only, a depth sensor nothing).

Per sample of sensor s at step k: the bias b advances one exact random-walk step, b += q sqrt(period)
N(0, 1); the reading is z = x[indices] + b + sigma N(0, 1), with sigma the outlier width on an outlier
sample; a dropped sample is drawn (so that the other draws do not depend on it) and discarded. Time
is kept as integer steps of the control period ``dt`` so that sampling and release never depend on float
round-off: every period and delay must be a whole multiple of ``dt``. Each sensor draws from its own
generator, spawned from ``numpy.random.SeedSequence(seed)``, so adding a sensor does not change the
others' noise; ``seed=None`` draws fresh entropy (unseeded).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

#: The names of the state components a sensor may read: the 6-DOF pose, then the body velocity.
POSE = ("x", "y", "z", "phi", "theta", "psi")
VELOCITY = ("u", "v", "w", "p", "q", "r")


@dataclass(frozen=True, eq=False)
class Measurement:
    """One reading ``values`` of the state components ``indices`` (of [eta; nu]), valid at ``time`` (s).

    ``std`` is the noise the sensor states for each value (the observer's R); ``sensor`` names the
    sensor, so that an observer can tell whose bias a value carries.
    """

    time: float
    indices: tuple[int, ...]
    values: np.ndarray
    std: np.ndarray
    sensor: str = ""

    def __post_init__(self) -> None:
        if not np.isfinite(self.time):
            raise ValueError(f"Measurement.time must be finite, got {self.time!r}")
        indices = tuple(int(i) for i in self.indices)
        if not indices or len(set(indices)) != len(indices) or min(indices) < 0:
            raise ValueError(
                f"Measurement.indices must be distinct non-negative indices, got {self.indices!r}"
            )
        object.__setattr__(self, "indices", indices)
        for name, positive in (("values", False), ("std", True)):
            array = np.array(getattr(self, name), dtype=float)
            if array.shape != (len(indices),) or not np.all(np.isfinite(array)):
                raise ValueError(
                    f"Measurement.{name} must be {len(indices)} finite values (one per index), got "
                    f"{getattr(self, name)!r}"
                )
            if positive and np.any(array <= 0.0):
                raise ValueError(f"Measurement.std must be positive, got {getattr(self, name)!r}")
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @classmethod
    def _of_sensor(
        cls, time: float, indices: tuple[int, ...], values: np.ndarray, std: np.ndarray, sensor: str
    ) -> Measurement:
        """A reading a :class:`SensorSuite` takes itself: ``indices`` a tuple of distinct ints, ``values``
        a new float array of finite values and ``std`` a read-only array of positive ones, as its
        channel guarantees, so the checks of ``__post_init__`` (kept for readings given by a user) are
        skipped; ``values`` is made read-only in place."""
        values.setflags(write=False)
        reading = object.__new__(cls)
        reading.__dict__.update(time=time, indices=indices, values=values, std=std, sensor=sensor)
        return reading

    @classmethod
    def of_state(
        cls,
        time: float,
        *,
        eta: np.ndarray | None = None,
        nu: np.ndarray | None = None,
        eta_std: float | np.ndarray = 1.0,
        nu_std: float | np.ndarray = 1.0,
        sensor: str = "",
    ) -> Measurement:
        """A reading of the whole pose ``eta`` and / or the whole velocity ``nu`` (dofs values each)."""
        if eta is None and nu is None:
            raise ValueError("a Measurement needs eta, nu or both")
        parts = [np.atleast_1d(np.asarray(p, dtype=float)) for p in (eta, nu) if p is not None]
        dofs = parts[0].size
        offset = 0 if eta is not None else dofs
        values = np.concatenate(parts)
        stds = np.concatenate(
            [
                np.broadcast_to(np.asarray(s, dtype=float), (dofs,))
                for p, s in ((eta, eta_std), (nu, nu_std))
                if p is not None
            ]
        )
        return cls(time, tuple(range(offset, offset + values.size)), values, stds, sensor)


def _steps(value: float, dt: float, name: str) -> int:
    steps = round(value / dt)
    if abs(steps * dt - value) > 1e-9 * max(dt, value):
        raise ValueError(f"{name} = {value!r} s must be a whole multiple of dt = {dt!r} s")
    return steps


def _per_component(name: str, values: tuple[float, ...], count: int, *, positive: bool) -> None:
    array = np.asarray(values, dtype=float)
    if array.shape != (count,) or not np.all(np.isfinite(array)):
        raise ValueError(f"Sensor.{name} needs {count} finite values (one per component), got {values!r}")
    if np.any(array <= 0.0) if positive else np.any(array < 0.0):
        kind = "positive" if positive else "non-negative"
        raise ValueError(f"Sensor.{name} must be {kind}, got {values!r}")


@dataclass(frozen=True)
class Sensor:
    """One sensor of a suite (module docstring); every tuple has one value per component of ``measures``.

    Attributes
    ----------
    name : str
        A label, unique within a suite (``"ahrs"``, ``"dvl"``, ...).
    measures : tuple of str
        The state components read, from :data:`POSE` and :data:`VELOCITY`.
    noise : tuple of float
        White-noise standard deviation per component (m, rad, m/s, rad/s); positive.
    period : float
        Seconds between samples.
    delay : float
        Seconds from sampling to arrival.
    bias_std : tuple of float, optional
        Standard deviation of the constant turn-on bias (empty: none).
    bias_walk : tuple of float, optional
        Random-walk intensity of the bias, units per sqrt(s) (empty: none).
    dropout : float
        Probability that a sample is lost.
    outlier : float
        Probability that a sample is an outlier.
    outlier_scale : float
        An outlier's noise, in multiples of ``noise``.
    """

    name: str
    measures: tuple[str, ...]
    noise: tuple[float, ...]
    period: float
    delay: float = 0.0
    bias_std: tuple[float, ...] = ()
    bias_walk: tuple[float, ...] = ()
    dropout: float = 0.0
    outlier: float = 0.0
    outlier_scale: float = 10.0

    def __post_init__(self) -> None:
        unknown = [c for c in self.measures if c not in POSE + VELOCITY]
        if not self.measures or unknown or len(set(self.measures)) != len(self.measures):
            raise ValueError(
                f"Sensor {self.name!r}: measures must be distinct names of {POSE + VELOCITY}, got "
                f"{self.measures!r}"
            )
        count = len(self.measures)
        _per_component("noise", self.noise, count, positive=True)
        for name in ("bias_std", "bias_walk"):
            if getattr(self, name):
                _per_component(name, getattr(self, name), count, positive=False)
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise ValueError(f"Sensor {self.name!r}: period must be positive, got {self.period!r}")
        if not (math.isfinite(self.delay) and self.delay >= 0.0):
            raise ValueError(f"Sensor {self.name!r}: delay must be non-negative, got {self.delay!r}")
        for name in ("dropout", "outlier"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ValueError(
                    f"Sensor {self.name!r}: {name} must lie in [0, 1), got {getattr(self, name)!r}"
                )
        if not (math.isfinite(self.outlier_scale) and self.outlier_scale >= 1.0):
            raise ValueError(f"Sensor {self.name!r}: outlier_scale must be >= 1, got {self.outlier_scale!r}")

    @property
    def biased(self) -> bool:
        """True when the readings carry a bias (a turn-on value or a random walk)."""
        return any(v > 0.0 for v in (*self.bias_std, *self.bias_walk))


class _Channel:
    """One sensor of a suite at run time: its indices into the state, steps, bias and generator."""

    def __init__(self, sensor: Sensor, names: tuple[str, ...], dt: float, seed: np.random.SeedSequence):
        kept = [j for j, c in enumerate(sensor.measures) if c in names]
        self.sensor = sensor
        self.indices = tuple(names.index(sensor.measures[j]) for j in kept)
        self._rows = np.array(self.indices, dtype=int)
        self.noise = np.asarray(sensor.noise, dtype=float)[kept]
        self.noise.setflags(write=False)  # every reading's std, shared
        self._outlier_noise = self.noise * sensor.outlier_scale
        self.period = _steps(sensor.period, dt, f"Sensor {sensor.name!r}: period")
        self.delay = _steps(sensor.delay, dt, f"Sensor {sensor.name!r}: delay")
        self.walk = (
            np.asarray(sensor.bias_walk, dtype=float)[kept] * math.sqrt(sensor.period)
            if sensor.bias_walk
            else np.zeros(len(kept))
        )
        self.rng = np.random.default_rng(seed)
        start = np.asarray(sensor.bias_std, dtype=float)[kept] if sensor.bias_std else np.zeros(len(kept))
        self.bias = start * self.rng.standard_normal(len(kept))

    def sample(self, step: int, state: np.ndarray, dt: float) -> Measurement | None:
        count = len(self.indices)
        self.bias = self.bias + self.walk * self.rng.standard_normal(count)
        noise = self.rng.standard_normal(count)
        lost, wild = self.rng.random(2)
        if lost < self.sensor.dropout:
            return None
        sigma = self._outlier_noise if wild < self.sensor.outlier else self.noise
        values = state[self._rows] + self.bias + sigma * noise
        if not np.isfinite(values).all():  # the checking constructor says what is wrong
            return Measurement(step * dt, self.indices, values, self.noise, self.sensor.name)
        return Measurement._of_sensor(step * dt, self.indices, values, self.noise, self.sensor.name)


class SensorSuite:
    """Seeded sensors stepped with the plant: ``readings(k, state)`` at every control step k.

    Parameters
    ----------
    sensors : tuple of Sensor
        The suite; names must be distinct.
    names : tuple of str
        The names of the state's components in order (the vehicle's pose, then velocity names).
    dt : float
        The control (plant) step; every period and delay must be a multiple of it.
    seed : int, SeedSequence or None
        Seed of the noise; ``None`` draws fresh entropy.
    """

    def __init__(
        self,
        sensors: tuple[Sensor, ...],
        names: tuple[str, ...],
        dt: float,
        seed: int | np.random.SeedSequence | None,
    ) -> None:
        if not (np.isfinite(dt) and dt > 0.0):
            raise ValueError(f"dt must be positive, got {dt!r}")
        labels = [s.name for s in sensors]
        if len(set(labels)) != len(labels):
            raise ValueError(f"sensor names must be distinct, got {labels!r}")
        self.dt = float(dt)
        self.size = len(names)
        root = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        streams = root.spawn(len(sensors))
        channels = [
            _Channel(s, tuple(names), self.dt, stream) for s, stream in zip(sensors, streams, strict=True)
        ]
        self._channels = [c for c in channels if c.indices]
        self._pending: deque[tuple[int, Measurement]] = deque()

    @property
    def max_delay(self) -> float:
        """The longest delay of the sensors that read something of this state, s."""
        return max((c.delay for c in self._channels), default=0) * self.dt

    @property
    def sensors(self) -> tuple[Sensor, ...]:
        """The sensors that read at least one component of this state."""
        return tuple(c.sensor for c in self._channels)

    def bias(self, name: str) -> np.ndarray:
        """The present bias of sensor ``name`` on the components it reads of this state."""
        for channel in self._channels:
            if channel.sensor.name == name:
                return channel.bias.copy()
        raise KeyError(f"no sensor {name!r} reads this state; sensors: {[s.name for s in self.sensors]}")

    def readings(self, step: int, state: np.ndarray) -> tuple[Measurement, ...]:
        """Sample the sensors due at step k; return the readings arriving at k, oldest sample first.

        Call once per step with increasing k; a reading sampled at step j of a sensor with delay d
        arrives at step j + d / dt and is stamped j dt.
        """
        if np.shape(state) != (self.size,):
            raise ValueError(f"state must have shape ({self.size},), got {np.shape(state)}")
        for channel in self._channels:
            if step % channel.period == 0:
                reading = channel.sample(step, state, self.dt)
                if reading is not None:
                    self._pending.append((step + channel.delay, reading))
        if not self._pending:
            return ()
        arrived = [m for due, m in self._pending if due <= step]
        if arrived:
            self._pending = deque((due, m) for due, m in self._pending if due > step)
        return tuple(sorted(arrived, key=lambda m: m.time))
