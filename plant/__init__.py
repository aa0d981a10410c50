"""Vehicle data and physics: Odin's parameters and thrusters, Eq. 1, thruster faults W(t), integration.

>>> from plant import ODIN, Plant, PAPER_FAULTS
>>> PAPER_FAULTS.at(10.5)
array([1.  , 0.75, 0.5 , 1.  ])
"""

from plant.dynamics import casadi_rhs, generalised_force, rhs
from plant.faults import PAPER_FAULTS, FaultSchedule, healthy
from plant.parameters import ODIN, OdinParameters
from plant.vehicle import Plant

__all__ = [
    "ODIN",
    "PAPER_FAULTS",
    "FaultSchedule",
    "OdinParameters",
    "Plant",
    "casadi_rhs",
    "generalised_force",
    "healthy",
    "rhs",
]
