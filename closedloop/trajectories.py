"""Desired trajectories eta_d(t) with analytic derivatives: the circle (Sec. 5.1) and the sinusoid (Sec. 5.2).

A trajectory is anything with ``sample(times) -> Samples``: eta_d, eta_d' and eta_d'' at the given
times, as (N, 3) arrays. The closed loop samples it once, vectorised, before the loop starts. To track
your own path, write a frozen dataclass with such a method (analytic derivatives, or any exact ones);
:func:`tangent_heading` gives the heading, yaw rate and yaw acceleration of "nose along the path" from
the path's first three derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np


class Samples(NamedTuple):
    """eta_d = (x_d, y_d, psi_d), eta_d' and eta_d'' at N times, each (N, 3)."""

    eta: np.ndarray
    eta_dot: np.ndarray
    eta_ddot: np.ndarray


class Trajectory(Protocol):
    def sample(self, times: np.ndarray) -> Samples:
        """eta_d and its first two derivatives at ``times`` (N,)."""
        ...


def tangent_heading(
    d1: np.ndarray, d2: np.ndarray, d3: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """psi = atan2(y', x') (unwrapped along the samples), psi' and psi'' from the path derivatives.

    ``d1``, ``d2``, ``d3`` are (N, 2): (x', y'), (x'', y''), (x''', y'''). With n = x' y'' - y' x''
    and m = x'^2 + y'^2: psi' = n / m and psi'' = (n' m - n m') / m^2, n' = x' y''' - y' x''',
    m' = 2 (x' x'' + y' y''). The path speed must not vanish. Unwrapping assumes the samples are dense
    enough that psi changes by less than pi between neighbours.
    """
    n = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    m = d1[:, 0] ** 2 + d1[:, 1] ** 2
    n_dot = d1[:, 0] * d3[:, 1] - d1[:, 1] * d3[:, 0]
    m_dot = 2.0 * (d1[:, 0] * d2[:, 0] + d1[:, 1] * d2[:, 1])
    psi = np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))
    return psi, n / m, (n_dot * m - n * m_dot) / m**2


@dataclass(frozen=True)
class Circle:
    """Sec. 5.1: x_d = c_x + R sin(w t), y_d = c_y - R cos(w t), psi_d = w t (defaults R = 1, w = 0.5)."""

    radius: float = 1.0
    rate: float = 0.5
    centre: tuple[float, float] = (0.0, 0.0)

    def sample(self, times: np.ndarray) -> Samples:
        t = np.asarray(times, dtype=float)
        w, big_r = self.rate, self.radius
        s, c = np.sin(w * t), np.cos(w * t)
        zero, one = np.zeros_like(t), np.ones_like(t)
        eta = np.column_stack([self.centre[0] + big_r * s, self.centre[1] - big_r * c, w * t])
        eta_dot = np.column_stack([big_r * w * c, big_r * w * s, w * one])
        eta_ddot = np.column_stack([-big_r * w * w * s, big_r * w * w * c, zero])
        return Samples(eta, eta_dot, eta_ddot)


@dataclass(frozen=True)
class Sinusoid:
    """Sec. 5.2: x_d = v t, y_d = A sin(w t), psi_d = atan2(y_d', x_d') (defaults v = 0.2, A = 2, w = 0.5).

    The paper prints psi_d = atan2(y_d' / x_d'); we read it as the two-argument atan2(y_d', x_d'), which
    gives the printed initial heading 1.3734 rad = atan2(1, 0.2), and unwrap it.
    """

    speed: float = 0.2
    amplitude: float = 2.0
    rate: float = 0.5

    def sample(self, times: np.ndarray) -> Samples:
        t = np.asarray(times, dtype=float)
        a, w = self.amplitude, self.rate
        s, c = np.sin(w * t), np.cos(w * t)
        zero, speed = np.zeros_like(t), np.full_like(t, self.speed)
        d1 = np.column_stack([speed, a * w * c])
        d2 = np.column_stack([zero, -a * w**2 * s])
        d3 = np.column_stack([zero, -a * w**3 * c])
        psi, r, r_dot = tangent_heading(d1, d2, d3)
        eta = np.column_stack([self.speed * t, a * s, psi])
        return Samples(eta, np.column_stack([d1, r]), np.column_stack([d2, r_dot]))
