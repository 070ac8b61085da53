"""uForce scaling, tip-force limiting and force filtering (seed slides 91-97).

A leaf package: numpy and filterpy only, free of any simulator, shared by the cooperative
(steady-hand) and teleoperated (master/slave) modes.

Sign convention: the tip force F_t is the force the tool tip exerts ON the tissue (what the
tool's sensor reports in the seed's uForce law); the tissue pushes back on the tool with -F_t.
"""

from scaling.admittance import AdmittanceParams, cooperative_velocity, uforce_velocity
from scaling.config import ScalingConfig, parse_scaling
from scaling.errors import ScalingConfigError, ScalingError
from scaling.feedback import FeedbackParams, saturate_norm, teleop_feedback_force
from scaling.force_filter import FilterParams, SteadyStateDesign, TipForceFilter, design_force_filter
from scaling.limiting import LimitParams, limit_distribution, limit_velocity
from scaling.local_minimization import LateralParams, local_minimization_velocity
from scaling.scalers import CooperativeScaler, ScalerStatus, TeleopScaler

__all__ = [
    "AdmittanceParams",
    "CooperativeScaler",
    "FeedbackParams",
    "FilterParams",
    "LateralParams",
    "LimitParams",
    "ScalerStatus",
    "ScalingConfig",
    "ScalingConfigError",
    "ScalingError",
    "SteadyStateDesign",
    "TeleopScaler",
    "TipForceFilter",
    "cooperative_velocity",
    "design_force_filter",
    "limit_distribution",
    "limit_velocity",
    "local_minimization_velocity",
    "parse_scaling",
    "saturate_norm",
    "teleop_feedback_force",
    "uforce_velocity",
]
