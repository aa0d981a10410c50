"""Null-space excitation: thrust that moves the thrusters apart without moving the vehicle.

An over-actuated vehicle (m thrusters, rank B = k < m) has a null space: a thrust change n with
B diag(w) n = 0 changes no force or moment (Eq. 16's achieved wrench is the same). Adding a known,
persistently exciting signal along it makes each thruster's effectiveness observable to the fault
estimator (``estimation.identification``): if the weights w the allocator assumes are the true ones,
the vehicle does not feel the excitation; if a thruster is weaker than assumed, the vehicle moves
with the excitation's signal, in proportion to the error.

Per call, with the method's thrust T0, the bounds [l, u] the allocation respected (static or per
call), the static bounds [l_s, u_s] and the excitation's direction n(t) at full amplitude
(``Excitation.direction``):

* utilisation rho = max_i T0_i / u_s,i (T0_i / l_s,i for T0_i < 0); the excitation fades linearly
  from full to off as rho goes from ``off_above - fade`` to ``off_above`` (off near saturation);
* margin: alpha = budget * min_i [(u_i - T0_i) / n_i over n_i > 0, (T0_i - l_i) / -n_i over
  n_i < 0]: it uses at most the share ``budget`` of the room the demand leaves each thruster, so no
  thrust leaves its bounds (the final clip only removes round-off);
* T = T0 + level n(t), level = min(1, fade, alpha) in [0, 1], reported as ``Allocation.excitation``.

**Why a wrapper and not an allocator option.** An :class:`~allocators.base.Allocator` is a
time-free map demand -> thrust; its :class:`~allocators.base.Plan` is immutable, cached per weight
vector and shared between threads, and ``allocate_many`` solves rows in any order. The excitation is
a function of time, so it cannot live inside that contract without a clock in every plan (state, no
longer thread-safe or cacheable) or a time argument on all eighteen methods and the safety net.
:class:`Excited` composes instead: any allocator answers first (its ``outcome``, ``rescue`` and
``fallback`` are kept), then the excitation moves the thrust along the null space of the weights the
allocation assumed, and the caller passes the time explicitly (``closedloop.simulate`` passes t_k).
``outcome`` stays the method's: the demand is met exactly as before, but the thrust no longer
minimises the method's cost; ``excitation > 0`` says by how much it was moved.

Spectra: :class:`MultiSine` (stated frequencies, Schroeder phases, one subset of the frequencies per
null-space direction) or :class:`Prbs` (a maximum-length sequence, ``scipy.signal.max_len_seq``, one
shifted copy per direction). Identification needs at least one frequency per null-space direction
(``m - rank B``: 1 on Odin, 2 on the Heavy); with fewer, the extra directions reuse a frequency in
quadrature.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.linalg import null_space

from allocators.base import Allocator
from allocators.results import Allocation

__all__ = ["Excitation", "Excited", "MultiSine", "Prbs", "weighted_null_space"]


@dataclass(frozen=True)
class MultiSine:
    """A sum of sines at ``frequencies`` (Hz), Schroeder phases, each direction's sum scaled to |s| <= 1.

    Direction j of d gets the frequencies ``frequencies[j::d]``; if there are fewer frequencies than
    directions, direction j reuses ``frequencies[j % r]`` shifted by a quarter period per reuse.
    """

    frequencies: tuple[float, ...] = (0.3, 0.47, 0.71)

    def __post_init__(self) -> None:
        values = tuple(float(f) for f in self.frequencies)
        if not values or not all(math.isfinite(f) and f > 0.0 for f in values):
            raise ValueError(f"MultiSine.frequencies must be positive and finite, got {self.frequencies!r}")
        object.__setattr__(self, "frequencies", values)

    def signal(self, time: float, directions: int) -> np.ndarray:
        """s(t) (directions,), each entry in [-1, 1]."""
        r = len(self.frequencies)
        out = np.empty(directions)
        for j in range(directions):
            if j < r:
                chosen = self.frequencies[j::directions]
                shift = 0.0
            else:
                chosen, shift = (self.frequencies[j % r],), 0.5 * math.pi * (j // r)
            phases = [-math.pi * i * (i + 1) / len(chosen) for i in range(len(chosen))]
            out[j] = sum(
                math.sin(2.0 * math.pi * f * time + p + shift) for f, p in zip(chosen, phases, strict=True)
            ) / len(chosen)
        return out


@lru_cache(maxsize=8)
def _sequence(bits: int) -> np.ndarray:
    # imported here: scipy.signal (and the scipy.stats it imports) take seconds to import, which every
    # closed loop paid through closedloop.simulate -> allocators.excitation, PRBS or not
    from scipy.signal import max_len_seq

    sequence = 2.0 * max_len_seq(bits)[0].astype(float) - 1.0
    sequence.setflags(write=False)
    return sequence


@dataclass(frozen=True)
class Prbs:
    """A pseudo-random binary sequence of +-1 held for ``period`` s: an MLS of ``bits`` bits.

    Direction j of d reads the same sequence shifted by j (2^bits - 1) / d chips (an MLS is nearly
    uncorrelated with its shifts).
    """

    period: float = 0.5
    bits: int = 7

    def __post_init__(self) -> None:
        if not (math.isfinite(self.period) and self.period > 0.0):
            raise ValueError(f"Prbs.period must be positive and finite, got {self.period!r}")
        if not 2 <= self.bits <= 24:
            raise ValueError(f"Prbs.bits must lie in [2, 24], got {self.bits!r}")

    def signal(self, time: float, directions: int) -> np.ndarray:
        """s(t) (directions,), each entry +-1."""
        sequence = _sequence(self.bits)
        chip = math.floor(time / self.period + 1e-9)
        offsets = (np.arange(directions) * sequence.size) // max(directions, 1)
        return np.array(sequence[(chip + offsets) % sequence.size])


@dataclass(frozen=True)
class Excitation:
    """What null-space excitation to add, and how much room it may take (module docstring).

    Attributes
    ----------
    amplitude : float
        The peak normalised thrust the excitation adds to any thruster at full level, in (0, 1].
    spectrum : MultiSine or Prbs
        The signal along the null-space directions.
    budget : float
        The share in (0, 1] of each thruster's margin to its bounds that the excitation may use.
    start, duration : float
        The excitation is on for ``start <= t < start + duration`` s (``duration`` may be infinite).
    off_above : float
        The utilisation of the method's thrust at which the excitation is off, in (0, 1].
    fade : float
        The width of the linear fade below ``off_above``, in (0, off_above].
    """

    amplitude: float = 0.1
    spectrum: MultiSine | Prbs = MultiSine()
    budget: float = 0.5
    start: float = 0.0
    duration: float = math.inf
    off_above: float = 0.9
    fade: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.amplitude) and 0.0 < self.amplitude <= 1.0):
            raise ValueError(f"Excitation.amplitude must lie in (0, 1], got {self.amplitude!r}")
        if not isinstance(self.spectrum, MultiSine | Prbs):
            raise ValueError(f"Excitation.spectrum must be a MultiSine or a Prbs, got {self.spectrum!r}")
        if not (math.isfinite(self.budget) and 0.0 < self.budget <= 1.0):
            raise ValueError(f"Excitation.budget must lie in (0, 1], got {self.budget!r}")
        if not (math.isfinite(self.start) and self.start >= 0.0):
            raise ValueError(f"Excitation.start must be finite and >= 0, got {self.start!r}")
        if not (self.duration > 0.0):
            raise ValueError(f"Excitation.duration must be positive, got {self.duration!r}")
        if not (math.isfinite(self.off_above) and 0.0 < self.off_above <= 1.0):
            raise ValueError(f"Excitation.off_above must lie in (0, 1], got {self.off_above!r}")
        if not (math.isfinite(self.fade) and 0.0 < self.fade <= self.off_above):
            raise ValueError(f"Excitation.fade must lie in (0, off_above], got {self.fade!r}")

    def active(self, time: float) -> bool:
        """Whether ``time`` lies in the excitation's window."""
        return self.start <= time < self.start + self.duration

    def direction(self, basis: np.ndarray, time: float) -> np.ndarray:
        """n(t) = amplitude Z s(t) / max_i sum_j |Z_ij| (m,): peak |n_i| <= amplitude for any s in [-1, 1]."""
        if basis.shape[1] == 0:
            return np.zeros(basis.shape[0])
        peak = float(np.abs(basis).sum(axis=1).max())
        return (self.amplitude / peak) * (basis @ self.spectrum.signal(time, basis.shape[1]))


def weighted_null_space(effectiveness: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """An orthonormal basis Z (m, d) of the null space of B diag(w) (``scipy.linalg.null_space``).

    With one direction its sign is fixed (largest entry positive), so the basis does not flip between
    calls with nearby weights.
    """
    basis = null_space(np.asarray(effectiveness, dtype=float) * np.asarray(weights, dtype=float))
    if basis.shape[1] == 1 and basis[np.argmax(np.abs(basis[:, 0])), 0] < 0.0:
        basis = -basis
    return basis


def utilisation(thrust: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """max_i T_i / u_i (T_i / l_i where T_i < 0): the share of the static range used, lower < 0 < upper."""
    return float(np.max(np.where(thrust >= 0.0, thrust / upper, thrust / lower), initial=0.0))


def room(thrust: np.ndarray, direction: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> float:
    """The largest alpha >= 0 with lower <= thrust + alpha direction <= upper (a ratio test; inf if free)."""
    up, down = direction > 0.0, direction < 0.0
    ratios = np.concatenate(
        [(upper[up] - thrust[up]) / direction[up], (lower[down] - thrust[down]) / direction[down]]
    )
    return max(float(np.min(ratios, initial=math.inf)), 0.0)


class Excited:
    """Any allocator with null-space excitation added to its answers (module docstring).

    Parameters
    ----------
    allocator : Allocator
        Answers every demand first; its bounds are the static bounds of the fade.
    excitation : Excitation
        The signal, amplitude and budget.

    Notes
    -----
    The null-space basis is computed per weight vector and kept for the last few (the loop re-plans
    rarely, ``closedloop.fault_knowledge.RECONFIGURE``).
    """

    def __init__(self, allocator: Allocator, excitation: Excitation) -> None:
        if not isinstance(allocator, Allocator):
            raise TypeError(f"Excited needs an Allocator, got {allocator!r}")
        if not isinstance(excitation, Excitation):
            raise TypeError(f"Excited needs an Excitation, got {excitation!r}")
        self.allocator = allocator
        self.excitation = excitation
        self._bases: dict[bytes, np.ndarray] = {}

    def __repr__(self) -> str:
        return f"Excited({self.allocator!r}, {self.excitation!r})"

    def allocate(
        self,
        demand: np.ndarray,
        weights: np.ndarray | None = None,
        *,
        time: float,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
    ) -> Allocation:
        """The allocator's ``allocate(demand, weights, lower=, upper=)``, then :meth:`excite` at ``time``."""
        return self.excite(self.allocator.allocate(demand, weights, lower=lower, upper=upper), time)

    def excite(self, allocation: Allocation, time: float) -> Allocation:
        """``allocation`` with the excitation at ``time`` added within its bounds (module docstring).

        Returns
        -------
        Allocation
            The same allocation (``excitation`` 0) outside the window, near saturation, without a null
            space or margin; else a copy whose thrust is moved by ``excitation`` x n(t) and whose
            ``achieved`` equals the original's to round-off.
        """
        spec = self.excitation
        if not spec.active(time):
            return allocation
        base = allocation.thrust
        fade = (spec.off_above - utilisation(base, self.allocator.lower, self.allocator.upper)) / spec.fade
        if fade <= 0.0:
            return allocation
        direction = spec.direction(self._basis(allocation.effectiveness, allocation.weights), time)
        if not np.any(direction):
            return allocation
        lower, upper = allocation.bounds
        level = min(fade, 1.0, spec.budget * room(base, direction, lower, upper))
        if level <= 0.0:
            return allocation
        thrust = np.clip(base + level * direction, lower, upper)
        return replace(allocation, thrust=thrust, excitation=float(level))

    def _basis(self, effectiveness: np.ndarray, weights: np.ndarray) -> np.ndarray:
        key = np.asarray(weights, dtype=float).tobytes()
        basis = self._bases.get(key)
        if basis is None:
            if len(self._bases) >= 16:
                self._bases.clear()
            basis = self._bases[key] = weighted_null_space(effectiveness, weights)
        return basis
