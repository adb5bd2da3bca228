"""The attitude estimate (thesis 3.2.3-3.2.4): the global yaw search, the joint
least-squares refinement, and roll and pitch from a sea horizon alone."""

from seacam.attitude.estimator.estimate import AttitudeEstimator, e_skyline, estimate_attitude, estimate_sequence, \
    synthetic_skyline
from seacam.attitude.estimator.sea_horizon import sea_horizon_attitude
from seacam.attitude.estimator.types import AttitudeEstimate, AttitudeGuess, EstimateConfig

__all__ = ["AttitudeEstimator", "AttitudeEstimate", "AttitudeGuess", "EstimateConfig", "e_skyline",
           "estimate_attitude", "estimate_sequence", "synthetic_skyline", "sea_horizon_attitude"]
