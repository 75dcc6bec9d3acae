"""Pure numerical core (numpy/scipy/cvxpy). Never imports rclpy."""

from .errors import GaasError, InfeasibleError, InputError

__all__ = ["GaasError", "InfeasibleError", "InputError", "LTI", "Problem"]


def __getattr__(name: str) -> object:
    # LTI and Problem on first use: `from gaas_ros.core.errors import …` (the recorder, the CLI) then
    # imports neither numpy nor scipy
    if name in ("LTI", "Problem"):
        from . import systems

        return getattr(systems, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
