"""Odin's normalised thruster effectiveness, Eq. 12 as printed.

``plant.thrusters`` derives the same matrix from the geometry of Eq. 10 (R_z = 0.4816, alpha = 45 deg)
and the normalisation of Eq. 11; a test pins the two together.
"""

from __future__ import annotations

import numpy as np

ODIN_EFFECTIVENESS: np.ndarray = 0.25 * np.array(
    [
        [-1.0, 1.0, 1.0, -1.0],
        [1.0, 1.0, -1.0, -1.0],
        [1.0, -1.0, 1.0, -1.0],
    ]
)
ODIN_EFFECTIVENESS.setflags(write=False)
