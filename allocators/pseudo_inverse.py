"""Pseudo-inverse allocation and its saturation: Eqs. 13, 16, 17, T- and S-approximation (Sec. 4.2.2).

Four linear maps tau -> T, one per ``base``:

* ``pinv``: T = B^+ tau, the Moore-Penrose inverse of B; it ignores the weights, which is what a
  controller without fault accommodation does.
* ``wpinv``: T = (B W)^+ tau, the Moore-Penrose inverse of the *effective* matrix of Eq. 16. This is what
  reproduces the paper's Tables 1 and 2 (see docs/paper-errata.md).
* ``inverse``: Eq. 13, the dead columns deleted and the square rest inverted (:func:`inverse_map`).
* ``eq17``: T = W^-1 B^T (B W^-1 B^T)^-1 tau, Eq. 17 exactly as printed (computed as the same map
  W^-1/2 (B W^-1/2)^+, which judges rank on B's own singular values). It is the classical weighted
  least-norm solution (min sum_i w_i T_i^2 s.t. B T = tau), which solves B T = tau, *not* Eq. 16's
  B W T = tau: the printed formula and the tables disagree. Dead thrusters (w_i = 0) make W^-1 undefined;
  they are left out (W^+ in place of W^-1), i.e. Eq. 17 over the live thrusters.

and two ways back into the bounds [lower, upper] (the paper's [-1, 1] by default): ``truncate``
(T-approximation, clip each T_i) and ``scale`` (S-approximation, divide by the utilisation when it
exceeds 1, which keeps the direction of tau). Dead thrusters (:func:`allocators.rank.alive`) get no
thrust from any base but ``pinv``, which ignores the weights by design.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from allocators import exact
from allocators.base import Allocator, BatchSolution, Box, Plan, Solution, in_bounds
from allocators.errors import OptionError
from allocators.rank import RANK_TOL, effective_rank
from allocators.results import Outcome

Base = Literal["pinv", "wpinv", "eq17", "inverse"]
Saturation = Literal["truncate", "scale"]
BASES: tuple[str, ...] = ("pinv", "wpinv", "eq17", "inverse")
SATURATIONS: tuple[str, ...] = ("truncate", "scale")
#: A raw thrust within this of a bound counts as inside it (``unsaturated``) and is clipped onto it: the
#: map's product carries a few ulps of round-off (Table 1's T_4 = -1 comes out as -1.0000000000000002 on
#: some BLAS), which must not decide the outcome, nor whether ``hybrid`` starts QPSO. A choice: 1e-12 is
#: ~5000 ulps of 1, far above the round-off of a product of a few terms and far below any tolerance.
ROUND_OFF = 1e-12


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
        # W^-1 B^T (B W^-1 B^T)^+ = W^-1/2 (B W^-1/2)^+ (A^+ = A^T (A A^T)^+ with A = B W^-1/2): the same
        # map without forming the Gramian, which squares B's condition number and would judge its rank by
        # the squared singular values (RANK_TOL on B W^-1 B^T drops directions of B below 1e-5, not 1e-10)
        root = np.sqrt(np.divide(1.0, w, out=np.zeros_like(w), where=w > 0.0))  # (W^+)^1/2
        return root[..., :, None] * np.linalg.pinv(b * root[..., None, :], rtol=RANK_TOL)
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


def saturate(
    thrust: np.ndarray, saturation: Saturation, lower: np.ndarray, upper: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Bring thrust (..., m) into [lower, upper]: the saturated thrust and, per row, the :class:`Outcome`.

    ``truncate`` clips every T_i (T-approximation); ``scale`` divides T by its utilisation
    max_i max(T_i / upper_i, T_i / lower_i) when that exceeds 1 (S-approximation, which keeps the
    direction of T and so of tau; with the paper's [-1, 1] this is T / max(1, ||T||_inf)). A row within
    :data:`ROUND_OFF` of the bounds is ``unsaturated``, clipped onto them.
    """
    inside = np.all((thrust >= lower - ROUND_OFF) & (thrust <= upper + ROUND_OFF), axis=-1)
    if saturation == "truncate":
        limited, label = np.clip(thrust, lower, upper), Outcome.TRUNCATED
    else:
        limited, label = exact.direction_preserving(thrust, lower, upper), Outcome.SCALED
    limited = np.where(inside[..., None], np.clip(thrust, lower, upper), limited)
    return limited, np.where(inside, Outcome.UNSATURATED, label).astype(np.int8)


class PseudoInversePlan(Plan):
    """One linear map T = P tau for the plan's weights, then saturation (:func:`saturate`)."""

    def __init__(self, allocator: PseudoInverse, weights: np.ndarray) -> None:
        super().__init__(allocator, weights)
        self.base: Base = allocator.base
        self.saturation: Saturation = allocator.saturation
        linear = np.array(thrust_map(self.effectiveness, np.where(self.alive, self.weights, 0.0), self.base))
        if self.base != "pinv":  # an SVD leaves ~1e-18 in a dead thruster's row: it gets exactly nothing
            linear[~self.alive] = 0.0
        linear.setflags(write=False)
        self.map = linear
        self._inside = (self.lower - ROUND_OFF, self.upper + ROUND_OFF)  # the static band, for one call

    def raw_thrust(self, demand: np.ndarray) -> np.ndarray:
        """The pseudo-inverse solution before saturation (e.g. Table 1's T_4 = -1.12)."""
        return self.map @ np.asarray(demand, dtype=float)

    def _thrust(self, demand: np.ndarray) -> np.ndarray:
        return self._solve(demand, None).thrust

    def _solve(self, demand: np.ndarray, box: Box | None) -> Solution:
        if box is not None and self.saturation == "scale":  # scaling towards 0 cannot reach a box without 0
            return self.exact_solution(demand, box, "scale cannot honour per-call bounds: exact LP")
        lower, upper = (self.lower, self.upper) if box is None else box
        low, high = self._inside if box is None else (lower - ROUND_OFF, upper + ROUND_OFF)
        raw = self.map @ demand
        if in_bounds(raw, low, high, 0.0):  # one call: no array of outcomes
            return Solution(np.clip(raw, lower, upper), Outcome.UNSATURATED)
        if self.saturation == "truncate":
            return Solution(np.clip(raw, lower, upper), Outcome.TRUNCATED)
        return Solution(exact.direction_preserving(raw, lower, upper), Outcome.SCALED)

    def _solve_many(self, demands: np.ndarray) -> BatchSolution:
        thrust, outcome = saturate(demands @ self.map.T, self.saturation, self.lower, self.upper)
        return BatchSolution.uniform(thrust, outcome)


class PseudoInverse(Allocator):
    """``pinv``, ``wpinv``, ``wpinv-eq17``, ``inverse``, ``truncate``, ``scale``: a map, then saturation.

    Parameters
    ----------
    effectiveness, bounds, tolerance
        As for :class:`~allocators.base.Allocator`.
    base : {"pinv", "wpinv", "eq17", "inverse"}
        The linear map (module docstring).
    saturation : {"truncate", "scale"}
        T- or S-approximation (Sec. 4.2.2). With per-call bounds, truncation clips to them; scaling
        cannot reach a box that excludes zero, so it routes to the exact LP and says so in ``fallback``.
    """

    name = "wpinv"
    plan_type = PseudoInversePlan

    def __init__(
        self,
        effectiveness: np.ndarray | None = None,
        *,
        base: Base = "wpinv",
        saturation: Saturation = "truncate",
        bounds: tuple[object, object] | None = None,
        tolerance: float = 1e-6,
    ) -> None:
        if base not in BASES:
            raise OptionError(f"unknown pseudo-inverse base {base!r}; choose one of {', '.join(BASES)}")
        if saturation not in SATURATIONS:
            raise OptionError(f"unknown saturation {saturation!r}; choose one of {', '.join(SATURATIONS)}")
        self.base: Base = base
        self.saturation: Saturation = saturation
        super().__init__(effectiveness, bounds=bounds, tolerance=tolerance)

    def loses_rank(self, alive: np.ndarray) -> bool:
        """``pinv`` ignores the weights, so it cannot know about their rank loss (False); the other bases
        weight B and lose its rank with the dead columns (:meth:`Allocator.loses_rank`)."""
        return False if self.base == "pinv" else super().loses_rank(alive)

    def default_method(self) -> str:
        """The registry name of these options: ``pinv``, ``wpinv``, ``wpinv-eq17``, ``inverse``, ``scale``."""
        names = {"pinv": "pinv", "wpinv": "wpinv", "eq17": "wpinv-eq17", "inverse": "inverse"}
        if self.saturation == "truncate":
            return names[self.base]
        return "scale" if self.base == "wpinv" else f"scale(base={self.base})"

    def raw_thrust(self, demand: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
        """The pseudo-inverse solution before saturation (e.g. Table 1's T_4 = -1.12)."""
        plan = self.prepare(weights)
        assert isinstance(plan, PseudoInversePlan)
        return plan.raw_thrust(demand)
