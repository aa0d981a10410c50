"""When has a fault cost a thruster or a degree of freedom? One rule for every allocator.

Singular values below ``RANK_TOL`` times the largest count as zero, and a thruster is *dead* when its
column of B diag(w) is below ``DEAD_TOL`` times the largest column (or w_i = 0). Every method asks this
module, so ``wpinv``, ``linf``, QPSO and ``hybrid`` agree on whether B W is rank-deficient and on which
thrusters are alive: a nearly dead thruster with w = 1e-9 is dead to all of them.

``DEAD_TOL`` = 1e-6 is a choice: a thruster that gives a millionth of the strongest one's force moves
nothing a controller can see, while keeping it would make the attainable set a needle whose facets are
ill-conditioned (their offsets ~1e-9 relative), which is where exact maps lose digits.
"""

from __future__ import annotations

import numpy as np

#: Singular values below RANK_TOL * the largest count as zero.
RANK_TOL = 1e-10
#: A thruster whose column of B W is below DEAD_TOL * the largest column is dead (module docstring).
DEAD_TOL = 1e-6


def rank_of_singular_values(sigma: np.ndarray) -> np.ndarray:
    """The rank from singular values ``sigma`` (..., r), sorted descending as numpy returns them."""
    s = np.asarray(sigma, dtype=float)
    if s.shape[-1] == 0:
        return np.zeros(s.shape[:-1], dtype=int)
    return np.sum(s > RANK_TOL * s[..., :1], axis=-1) * (s[..., 0] > 0.0)


def effective_rank(matrix: np.ndarray) -> np.ndarray:
    """rank of ``matrix`` (..., k, n), stacked over leading axes, by the rule above."""
    return rank_of_singular_values(np.linalg.svd(np.asarray(matrix, dtype=float), compute_uv=False))


def alive(
    effectiveness: np.ndarray, weights: np.ndarray, column_norms: np.ndarray | None = None
) -> np.ndarray:
    """Which thrusters still act: w_i > 0 and ||w_i b_i|| > DEAD_TOL * max_j ||w_j b_j||.

    ``weights`` is (m,) or stacked (..., m); the mask has the same shape. ``column_norms``: the ||b_i||,
    if the caller keeps them (a plan per weight vector need not recompute them).
    """
    w = np.asarray(weights, dtype=float)
    if column_norms is None:
        column_norms = np.linalg.norm(np.asarray(effectiveness, dtype=float), axis=0)
    norms = column_norms * w
    largest = norms.max(axis=-1, keepdims=True)
    return (w > 0.0) & (norms > DEAD_TOL * largest)


class Decomposition:
    """The SVD pieces of an effective matrix A (k x n) that the solution set of A T = tau is made of.

    Every solution is T = ``pinv`` tau + ``null`` z when tau lies in range(A); ``range_basis`` U_r (k x r)
    projects any tau there (U_r U_r^T tau, the controllable part). The one copy of this construction.
    """

    def __init__(self, effective: np.ndarray) -> None:
        u, sigma, vh = np.linalg.svd(np.asarray(effective, dtype=float), full_matrices=True)
        rank = int(rank_of_singular_values(sigma))
        self.rank = rank
        self.range_basis = u[:, :rank]
        self.pinv = (vh[:rank].T / sigma[:rank]) @ u[:, :rank].T
        self.null = vh[rank:].T
        self.effective = np.asarray(effective, dtype=float)
        for array in (self.range_basis, self.pinv, self.null, self.effective):
            array.setflags(write=False)

    @property
    def rank_deficient(self) -> bool:
        return self.rank < self.effective.shape[0]

    @property
    def rows(self) -> np.ndarray:
        """U_r^T A (r x n): equality rows of full row rank even when A is rank-deficient."""
        return self.range_basis.T @ self.effective

    def controllable(self, demand: np.ndarray) -> np.ndarray:
        """The demand projected on range(A), U_r U_r^T tau: what these thrusters can deliver at all."""
        return self.range_basis @ (self.range_basis.T @ demand) if self.rank_deficient else demand

    def refine(self, thrust: np.ndarray, demand: np.ndarray) -> np.ndarray:
        """A solver's answer moved back onto A T = tau by the least-norm correction A^+ (tau - A T)."""
        return thrust + self.pinv @ (demand - self.effective @ thrust)
