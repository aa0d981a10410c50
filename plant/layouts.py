"""Normalised effectiveness matrices of thruster layouts beyond Odin, for tests and benchmarks.

Each function returns B_bar (k x m) built from a geometry with :mod:`plant.thrusters` and normalised as in
Eqs. 11-12 (row j divided by sum_i |B_ji|), so |T_i| <= 1 implies |tau_j| <= 1 like Odin's Eq. 12. Odin
has a 1-D null space (m - k = 1); these layouts have larger ones, where the exact ``linf`` needs its LP.
Body frame: x forward, y starboard, z down; DOFs ordered X, Y, (Z), (K, M), N as the builders return them.
"""

from __future__ import annotations

import numpy as np

from plant.thrusters import normalise, odin_effectiveness, planar_thrust_matrix, spatial_thrust_matrix


def odin() -> np.ndarray:
    """Odin, Eq. 12: 4 horizontal thrusters at 45 deg to the body axes, 3 DOF (X, Y, N), null space 1-D."""
    return odin_effectiveness()


def planar_six() -> np.ndarray:
    """A box-shaped surface vehicle, 6 fixed thrusters x 3 DOF (X, Y, N), null space 3-D.

    Two stern main thrusters at (-0.6, +-0.2) m push forward; two tunnel thrusters at (0.45, 0) and
    (-0.45, 0) m push to starboard; two bow corner thrusters at (0.5, +-0.3) m push at +-45 deg.
    """
    positions = np.array([[-0.6, 0.2], [-0.6, -0.2], [0.45, 0.0], [-0.45, 0.0], [0.5, 0.3], [0.5, -0.3]])
    angles = np.array([0.0, 0.0, np.pi / 2, np.pi / 2, np.pi / 4, -np.pi / 4])
    return normalise(planar_thrust_matrix(positions, angles))


def vectored_eight() -> np.ndarray:
    """A vectored ROV (BlueROV2-Heavy-like; dimensions illustrative), 8 thrusters x 6 DOF, null space 2-D.

    Four horizontal thrusters at (+-0.15, +-0.1, 0.05) m (slightly below the origin, so they also roll
    and pitch the vehicle) push at +-45 deg in the horizontal plane; four vertical thrusters at
    (+-0.12, +-0.22, 0) m push down. DOFs X, Y, Z, K, M, N.
    """
    s = np.sqrt(0.5)
    horizontal = np.array([[0.15, 0.1, 0.05], [0.15, -0.1, 0.05], [-0.15, 0.1, 0.05], [-0.15, -0.1, 0.05]])
    pushes = np.array([[s, -s, 0.0], [s, s, 0.0], [s, s, 0.0], [s, -s, 0.0]])
    vertical = np.array([[0.12, 0.22, 0.0], [0.12, -0.22, 0.0], [-0.12, 0.22, 0.0], [-0.12, -0.22, 0.0]])
    down = np.tile([0.0, 0.0, 1.0], (4, 1))
    return normalise(spatial_thrust_matrix(np.vstack([horizontal, vertical]), np.vstack([pushes, down])))


#: name -> builder, for parametrised tests and benchmarks.
LAYOUTS = {"odin": odin, "planar-six": planar_six, "vectored-eight": vectored_eight}


def random_weights(thrusters: int, count: int, rng: np.random.Generator, max_dead: int = 1) -> np.ndarray:
    """(count, m) weights (Eq. 14): partial faults w_i ~ U(0.3, 1), then 0 to ``max_dead`` thrusters dead."""
    weights = rng.uniform(0.3, 1.0, size=(count, thrusters))
    for row, dead in zip(weights, rng.integers(0, max_dead + 1, size=count), strict=True):
        row[rng.choice(thrusters, size=dead, replace=False)] = 0.0
    return weights


def attainable_demands(
    effectiveness: np.ndarray, weights: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """One demand per row of ``weights`` (N, m), tau = B W T0 with |T0_i| <= 1: attainable by construction.

    T0 is uniform in [-1, 1]^m, and on every other row rescaled to ||T0||_inf = 1 for larger demands: the
    l-inf optimum t* is at most ||T0||_inf <= 1 in either case.
    """
    thrust = rng.uniform(-1.0, 1.0, size=weights.shape)
    thrust[::2] /= np.max(np.abs(thrust[::2]), axis=1, keepdims=True)
    return np.einsum("km,nm->nk", effectiveness, weights * thrust)
