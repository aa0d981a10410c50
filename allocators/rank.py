"""When has a fault cost a degree of freedom? One rank rule for every allocator.

Singular values below ``RANK_TOL`` times the largest count as zero. Every method asks this module, so
``wpinv``, ``linf``, QPSO and ``hybrid`` agree on whether B W is rank-deficient (a nearly dead thruster with
w = 1e-12 is dead to all of them).
"""

from __future__ import annotations

import numpy as np

#: Singular values below RANK_TOL * max(sigma) count as zero.
RANK_TOL = 1e-10


def rank_of_singular_values(sigma: np.ndarray) -> np.ndarray:
    """The rank from singular values ``sigma`` (..., r), sorted descending as numpy returns them."""
    s = np.asarray(sigma, dtype=float)
    if s.shape[-1] == 0:
        return np.zeros(s.shape[:-1], dtype=int)
    return np.sum(s > RANK_TOL * s[..., :1], axis=-1) * (s[..., 0] > 0.0)


def effective_rank(matrix: np.ndarray) -> np.ndarray:
    """rank of ``matrix`` (..., k, n), stacked over leading axes, by the rule above."""
    return rank_of_singular_values(np.linalg.svd(np.asarray(matrix, dtype=float), compute_uv=False))
