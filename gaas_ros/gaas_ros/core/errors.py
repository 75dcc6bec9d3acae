"""Errors raised by the core: each says what was expected and what was found."""


class GaasError(Exception):
    """Base class of every error gaas_ros raises on purpose."""


class InputError(GaasError, ValueError):
    """Malformed input: wrong shape, non-finite value, unknown key, wrong type."""


class InfeasibleError(GaasError):
    """A synthesis problem has no solution in the searched range."""
