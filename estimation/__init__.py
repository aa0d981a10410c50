"""What the controller may know: a state observer (EKF), a thruster-weight (fault) estimator and an
isolating fault detector.

Both know the vehicle only through ``rhs(state, tau) -> state_dot`` (state = [eta; nu]) and, for the
fault estimator, the thrust-to-force map tau = scale * B diag(w) T. Nothing here imports closedloop,
controllers or allocators.
"""

from estimation.faults import Detection, FaultEstimate, FaultEstimatorSettings, ThrusterFaultEstimator
from estimation.isolation import IsolatingDetector, IsolationSettings
from estimation.observer import ExtendedKalmanFilter, ObserverSettings, StateEstimate, numerical_jacobian

__all__ = [
    "Detection",
    "ExtendedKalmanFilter",
    "FaultEstimate",
    "FaultEstimatorSettings",
    "IsolatingDetector",
    "IsolationSettings",
    "ObserverSettings",
    "StateEstimate",
    "ThrusterFaultEstimator",
    "numerical_jacobian",
]
