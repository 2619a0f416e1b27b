"""Errors raised by snake-statics.

Every error the project raises on purpose derives from :class:`SnakeStaticsError`,
so a caller (the command line, the node) can catch the project's own errors and
let programming errors through.
"""

__all__ = [
    "SnakeStaticsError",
    "ParameterError",
    "InputError",
    "NoEquilibriumError",
    "DataFormatError",
    "OutputError",
]


class SnakeStaticsError(Exception):
    """Base class of every error snake-statics raises on purpose."""


class ParameterError(SnakeStaticsError, ValueError):
    """A robot parameter is missing, of the wrong type or physically impossible."""


class InputError(SnakeStaticsError, ValueError):
    """A solver input (tensions, orientation, initial guess) is invalid."""


class NoEquilibriumError(SnakeStaticsError):
    """No static equilibrium with every joint angle in (-pi/2, pi/2) was found."""


class DataFormatError(SnakeStaticsError, ValueError):
    """A data file (parameter YAML, measured-data CSV) is malformed.

    The message names the file and, where it applies, the line and the column.
    """


class OutputError(SnakeStaticsError):
    """An output cannot be written: it is an input, exists without ``--force``, or the OS refused it."""
