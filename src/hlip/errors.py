"""One exception hierarchy for the whole library.

Every error raised on purpose by :mod:`hlip` derives from :class:`HLIPError`, so callers can catch the
family with one ``except``. Messages name the bad value and say what would be valid.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "HLIPError",
    "InfeasibleOrbit",
    "InvalidParameter",
    "ModelLoadError",
    "QPFailure",
    "SimulationError",
    "TrajOptFailed",
]


class HLIPError(Exception):
    """Base class of every error raised by hlip."""


class InvalidParameter(HLIPError, ValueError):
    """A parameter is out of its valid range (the message names the value and the range)."""

    def __init__(self, name: str, value: object, valid: str) -> None:
        self.name = name
        self.value = value
        self.valid = valid
        super().__init__(f"invalid {name} = {value!r}: must be {valid}")


class ConfigError(InvalidParameter):
    """A config tree, file or dotted key is invalid: an unknown key, a wrong type, a value outside the
    choices (the message names the dotted key, the value and what is valid; fix the file or the
    ``--set KEY=VALUE``). ``message`` replaces the default ``invalid KEY = VALUE: must be VALID`` text."""

    def __init__(self, name: str, value: object, valid: str, *, message: str | None = None) -> None:
        super().__init__(name, value, valid)
        if message is not None:
            self.args = (message,)


class InfeasibleOrbit(HLIPError):
    """No orbit of the requested kind exists for the requested data."""


class TrajOptFailed(HLIPError):
    """The trajectory optimization did not converge; the message says what to change."""


class SimulationError(HLIPError):
    """A simulation could not continue (e.g. no event found, state left the model's domain)."""


class ModelLoadError(HLIPError):
    """The robot model could not be loaded (set MENAGERIE_ROOT or pass --model PATH)."""


class QPFailure(HLIPError):
    """A quadratic program could not be solved and no fallback applied."""
