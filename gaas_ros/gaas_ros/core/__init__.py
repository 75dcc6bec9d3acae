"""Pure numerical core (numpy/scipy/cvxpy). Never imports rclpy."""

from .errors import GaasError, InfeasibleError, InputError
from .systems import LTI, Problem

__all__ = ["GaasError", "InfeasibleError", "InputError", "LTI", "Problem"]
