"""The bio-inspired shunting model of Eq. 3 (Yang et al., 2012), one per error component.

    dV/dt = -A V + (B - V) f(e) - (D + V) g(e),    f(e) = max(e, 0),  g(e) = max(-e, 0).

For a constant input the equation is linear in V, dV/dt = -(A + f + g) V + (B f - D g), so over one
sample with the input held (zero-order hold, as the closed loop does) its exact solution is

    V(t + dt) = V_inf + (V(t) - V_inf) exp(-(A + f + g) dt),   V_inf = (B f - D g) / (A + f + g),

a convex combination of V(t) and V_inf, with V_inf in (-D, B): the output stays in [-D, B] for any
input and any step, as Sec. 2.2.1 requires, without the step-size limit of an explicit Euler step.
"""

from __future__ import annotations

import numpy as np


def shunting_rate(v: np.ndarray, e: np.ndarray, a: float, b: float, d: float) -> np.ndarray:
    """Eq. 3: dV/dt = -A V + (B - V) f(e) - (D + V) g(e), f = max(e, 0), g = max(-e, 0).

    V stays in [-D, B] for any input, which is what bounds the velocity command of Eq. 4.
    """
    f = np.maximum(e, 0.0)
    g = np.maximum(-e, 0.0)
    return -a * v + (b - v) * f - (d + v) * g


def shunting_step(v: np.ndarray, e: np.ndarray, a: float, b: float, d: float, dt: float) -> np.ndarray:
    """V after ``dt`` with ``e`` held constant: the exact solution of Eq. 3 (see the module docstring)."""
    f = np.maximum(e, 0.0)
    g = np.maximum(-e, 0.0)
    rate = a + f + g
    target = (b * f - d * g) / rate
    return target + (v - target) * np.exp(-rate * dt)
