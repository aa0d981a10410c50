"""Pseudo-inverse allocation and its saturation: Eqs. 13, 16, 17, T- and S-approximation (Sec. 4.2.2).

Four linear maps tau -> T, one per ``base``:

* ``pinv``: T = B^+ tau, the Moore-Penrose inverse of B; it ignores the weights, which is what a
  controller without fault accommodation does.
* ``wpinv``: T = (B W)^+ tau, the Moore-Penrose inverse of the *effective* matrix of Eq. 16. This is what
  reproduces the paper's Tables 1 and 2 (see docs/paper-errata.md).
* ``inverse``: Eq. 13, the dead columns deleted and the square rest inverted (:func:`inverse_map`).
* ``eq17``: T = W^-1 B^T (B W^-1 B^T)^-1 tau, Eq. 17 exactly as printed. It is the classical weighted
  least-norm solution (min sum_i w_i T_i^2 s.t. B T = tau), which solves B T = tau, *not* Eq. 16's
  B W T = tau: the printed formula and the tables disagree. Dead thrusters (w_i = 0) make W^-1 undefined;
  they are left out (W^+ in place of W^-1), i.e. Eq. 17 over the live thrusters.

and two ways back into [-1, 1]: ``truncate`` (T-approximation, clip each T_i) and ``scale``
(S-approximation, divide by max_i |T_i| when it exceeds 1, which keeps the direction of tau).
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from allocators.base import Allocator, BatchSolution, Solution
from allocators.cache import WeightCache
from allocators.errors import OptionError
from allocators.rank import RANK_TOL, effective_rank

Base = Literal["pinv", "wpinv", "eq17", "inverse"]
Saturation = Literal["truncate", "scale"]
BASES: tuple[str, ...] = ("pinv", "wpinv", "eq17", "inverse")
SATURATIONS: tuple[str, ...] = ("truncate", "scale")


def thrust_map(effectiveness: np.ndarray, weights: np.ndarray, base: Base) -> np.ndarray:
    """The m x k matrix P with T = P tau for one ``base``; ``weights`` may be (m,) or stacked (..., m)."""
    b = np.asarray(effectiveness, dtype=float)
    w = np.asarray(weights, dtype=float)
    if base == "pinv":
        return np.broadcast_to(np.linalg.pinv(b, rtol=RANK_TOL), (*w.shape[:-1], *b.T.shape))
    if base == "wpinv":
        return np.linalg.pinv(b * w[..., None, :], rtol=RANK_TOL)
    if base == "inverse":
        rows = w.reshape(-1, w.shape[-1])
        maps = np.array([inverse_map(b, row) for row in rows]).reshape(len(rows), *b.T.shape)
        return maps.reshape(*w.shape[:-1], *b.T.shape)
    if base == "eq17":
        inverse_weights = np.divide(1.0, w, out=np.zeros_like(w), where=w > 0.0)  # W^+
        b_w_inv = b * inverse_weights[..., None, :]  # B W^-1
        return np.swapaxes(b_w_inv, -1, -2) @ np.linalg.pinv(b_w_inv @ b.T, rtol=RANK_TOL)
    raise OptionError(f"unknown pseudo-inverse base {base!r}; choose one of {', '.join(BASES)}")


def inverse_map(effectiveness: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 13 as a map: delete the dead columns of B W and invert the square rest, T_live = B_i^-1 tau.

    Where the live thrusters outnumber the DOFs (or have lost rank) the reduced system is solved in the
    least-norm sense instead. Either way the answer equals ``wpinv``'s: the Moore-Penrose inverse of a
    matrix with zero columns has zero rows there, and that of a non-singular square matrix is its inverse,
    so Eq. 13 is the special case of Eq. 16's pseudo-inverse (the tests pin this down).
    """
    alive = weights > 0.0
    reduced = effectiveness[:, alive] * weights[alive]
    square = reduced.shape[0] == reduced.shape[1] and effective_rank(reduced) == reduced.shape[0]
    result = np.zeros(effectiveness.T.shape)
    result[alive] = np.linalg.inv(reduced) if square else np.linalg.pinv(reduced, rtol=RANK_TOL)
    return result


def truncate(thrust: np.ndarray) -> np.ndarray:
    """T-approximation: clip every T_i to [-1, 1]."""
    return np.clip(thrust, -1.0, 1.0)


def scale(thrust: np.ndarray) -> np.ndarray:
    """S-approximation: T / max(1, ||T||_inf), row-wise; keeps the direction of T (and of tau)."""
    norm = np.max(np.abs(thrust), axis=-1, keepdims=True)
    return thrust / np.maximum(norm, 1.0)


def saturate(thrust: np.ndarray, saturation: Saturation) -> tuple[np.ndarray, np.ndarray]:
    """Apply ``truncate`` or ``scale``; return the saturated thrust and, per row, the status."""
    inside = np.max(np.abs(thrust), axis=-1) <= 1.0
    limited = truncate(thrust) if saturation == "truncate" else scale(thrust)
    label = "truncated" if saturation == "truncate" else "scaled"
    return limited, np.where(inside, "unsaturated", label)


def rank_deficient(effectiveness: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Whether B W has lost rank (a DOF no live thruster reaches); ``weights`` (m,) or stacked (..., m)."""
    b = np.asarray(effectiveness, dtype=float)
    return effective_rank(b * np.asarray(weights)[..., None, :]) < b.shape[0]


def _labelled(status: np.ndarray, deficient: np.ndarray | bool) -> np.ndarray:
    """Prefix "rank-deficient, " where the effective matrix has lost rank: the answer is least squares."""
    return np.where(deficient, np.char.add("rank-deficient, ", status), status)


def _check_saturation(saturation: str) -> None:
    if saturation not in SATURATIONS:
        raise OptionError(f"unknown saturation {saturation!r}; choose one of {', '.join(SATURATIONS)}")


class PseudoInverse(Allocator):
    """``pinv``, ``wpinv``, ``wpinv-eq17``, ``inverse``, ``truncate``, ``scale``: a map, then saturation.

    The map is built once per weight vector (an LRU, see ``allocators.cache``); batches
    group rows by their weight vector, so the work is one matrix product per distinct weight pattern.
    """

    name = "wpinv"

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        base: Base = "wpinv",
        saturation: Saturation = "truncate",
        tolerance: float = 1e-6,
    ) -> None:
        super().__init__(effectiveness, tolerance=tolerance)
        if base not in BASES:
            raise OptionError(f"unknown pseudo-inverse base {base!r}; choose one of {', '.join(BASES)}")
        _check_saturation(saturation)
        self.base: Base = base
        self.saturation: Saturation = saturation
        self._plans = WeightCache(
            lambda w: (thrust_map(self.effectiveness, w, self.base), bool(self._lost_rank(w)))
        )

    def _lost_rank(self, weights: np.ndarray) -> np.ndarray:
        """Whether to report rank loss for these weights; ``pinv`` ignores the weights, so cannot know."""
        return rank_deficient(self.effectiveness, weights) & (self.base != "pinv")

    def raw_thrust(self, demand: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """The pseudo-inverse solution before saturation (e.g. Table 1's T_4 = -1.12)."""
        w = np.ones(self.thrusters) if weights is None else np.asarray(weights, dtype=float)
        return self._plans(w)[0] @ np.asarray(demand, dtype=float)

    def _solve(self, demand: np.ndarray, weights: np.ndarray) -> Solution:
        linear, deficient = self._plans(weights)
        thrust, status = saturate(linear @ demand, self.saturation)
        return Solution(thrust, str(_labelled(status, deficient)))

    def _solve_many(self, demands: np.ndarray, weights: np.ndarray) -> BatchSolution:
        patterns, which = np.unique(weights, axis=0, return_inverse=True)
        maps = thrust_map(self.effectiveness, patterns, self.base)
        raw = np.einsum("nmk,nk->nm", maps[which.ravel()], demands)
        thrust, status = saturate(raw, self.saturation)
        status = _labelled(status, self._lost_rank(patterns)[which.ravel()])
        return BatchSolution(thrust, status.astype(object), np.zeros(len(demands), dtype=int))
