"""The project's one exception tree.

Every message says what was wrong, where (file, key, byte offset, message type)
and, where it helps, what to do. The CLI prints ``str(error)`` on one line and
exits with :attr:`UavEnergyError.exit_code`; no traceback for a user's bad input.
"""

from __future__ import annotations


class UavEnergyError(Exception):
    """Base class of every error the project raises on purpose."""

    exit_code = 1
    hint: str | None = None

    def __init__(self, message: str, *, hint: str | None = None) -> None:
        super().__init__(message)
        if hint is not None:
            self.hint = hint


class ParameterError(UavEnergyError, ValueError):
    """A vehicle parameter is missing, unknown or outside its valid range."""

    exit_code = 2

    def __init__(
        self, key: str, reason: str, *, source: str | None = None, hint: str | None = None
    ) -> None:
        self.key = key
        self.reason = reason
        self.source = source
        where = f" in {source}" if source else ""
        super().__init__(f"parameter '{key}'{where}: {reason}", hint=hint)

    def in_source(self, source: str) -> ParameterError:
        """The same error, now naming the file it came from."""
        return ParameterError(self.key, self.reason, source=source, hint=self.hint)


class InfeasibleError(UavEnergyError, ValueError):
    """The vehicle cannot do what was asked (fly a leg, hold a position, charge)."""

    exit_code = 3


class InputError(UavEnergyError):
    """A user's file or stream could not be read (mission, log, profile)."""

    exit_code = 2
