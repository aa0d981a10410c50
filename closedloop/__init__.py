"""Closed-loop simulation of Sec. 5: scenarios (data), ``simulate`` (the loop), ``metrics``, plots.

>>> from closedloop import simulate, metrics
>>> run = simulate("circle", allocator="linf")        # doctest: +SKIP
>>> metrics(run)["rms_position_error"]                 # doctest: +SKIP
"""

from closedloop import scenarios
from closedloop.metrics import metrics
from closedloop.report import Phase, RunReport, report
from closedloop.scenarios import Scenario
from closedloop.simulate import simulate
from closedloop.trajectories import Circle, Samples, Sinusoid, Trajectory, tangent_heading

__all__ = [
    "Circle",
    "Phase",
    "RunReport",
    "Samples",
    "Scenario",
    "Sinusoid",
    "Trajectory",
    "metrics",
    "report",
    "scenarios",
    "simulate",
    "tangent_heading",
]
