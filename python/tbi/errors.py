"""Exceptions raised by tbi.

Validation failures are ``ValueError`` subclasses so that generic code can catch them;
each carries the location it refers to, so the message names file, line and field.
"""

from __future__ import annotations


class TbiError(Exception):
    """Base class of the domain errors raised by tbi."""


class InputError(TbiError, ValueError):
    """Bad user input: a file or parameter that cannot be used as given.

    Attributes ``file``, ``line`` (1-based, or None) and ``field`` say where.
    """

    def __init__(self, reason: str, *, file: str | None = None, line: int | None = None,
                 field: str | None = None) -> None:
        self.reason = reason
        self.file = file
        self.line = line
        self.field = field
        where = []
        if file is not None:
            where.append(str(file))
        if line is not None:
            where.append(f"line {line}")
        if field is not None:
            where.append(f"field '{field}'")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {reason}" if prefix else reason)


class ModeFileError(InputError):
    """A mode file (native, ANSYS, ABAQUS/CalculiX, UFF) that cannot be read."""


class TrainFileError(InputError):
    """A train definition that cannot be used."""


class ScenarioError(InputError):
    """A scenario (TOML) or simulation parameter that cannot be used."""


class SimulationError(TbiError, RuntimeError):
    """The engine failed while integrating (e.g. a non-finite response)."""


class TbiWarning(UserWarning):
    """A run that breaks a code rule (mode cut-off, time step) but can still be computed."""
