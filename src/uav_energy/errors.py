"""The project's one exception tree.

Every message says what was wrong, where (file, key, byte offset, message type)
and, where it helps, what to do. The CLI prints ``str(error)`` on one line and
exits with :attr:`UavEnergyError.exit_code`; no traceback for a user's bad input.
"""

from __future__ import annotations

import unicodedata

_LINE_BREAKING = frozenset({"Cc", "Zl", "Zp"})  # control characters, line/paragraph separators


def one_line(text: str) -> str:
    """``text`` with every control character escaped as Python writes it in a string
    literal (a newline as ``\\n``, ESC as ``\\x1b``, U+2028 as ``\\u2028``).

    The one place where a message is kept on one line: a file name is quoted as the user
    gave it, and a name with a newline (or an escape sequence) in it would otherwise split
    the message or restyle the terminal. Every error the project raises and every error
    line the CLI prints goes through here."""
    if text.isprintable():
        return text
    return "".join(repr(c)[1:-1] if unicodedata.category(c) in _LINE_BREAKING else c for c in text)


class UavEnergyError(Exception):
    """Base class of every error the project raises on purpose.

    Its message and hint are kept on one line (:func:`one_line`), whatever file names
    they quote."""

    exit_code = 1
    hint: str | None = None

    def __init__(self, message: str, *, hint: str | None = None) -> None:
        super().__init__(one_line(str(message)))
        if hint is not None:
            self.hint = one_line(str(hint))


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


class MissionError(InputError):
    """A mission (file, built-in or MAVLink items) is malformed or cannot be flown as given.

    The message is one line naming the source and, when known, the line, the mission
    item and the key: ``survey.toml: key 'waypoint[3].hold_s': must be >= 0, got -5.0``.
    """

    def __init__(
        self,
        source: str,
        reason: str,
        *,
        key: str | None = None,
        line: int | None = None,
        item: int | None = None,
        hint: str | None = None,
    ) -> None:
        self.source = source
        self.reason = " ".join(str(reason).split())  # one line
        self.key = key
        self.line = line
        self.item = item
        where = []
        if line is not None:
            where.append(f"line {line}")
        if item is not None:
            where.append(f"item {item}")
        if key is not None:
            where.append(f"key '{key}'")
        place = f"{source}: {', '.join(where)}" if where else source
        super().__init__(f"{place}: {self.reason}", hint=hint)

    def with_source(self, source: str, *, key_prefix: str = "") -> MissionError:
        """The same error, now naming ``source`` (a file) and ``key_prefix`` + key."""
        key = self.key
        if key_prefix:
            key = f"{key_prefix}.{key}" if key else key_prefix
        return MissionError(
            source, self.reason, key=key, line=self.line, item=self.item, hint=self.hint
        )


class LogFormatError(InputError):
    """A log file (MCAP) is damaged, cut short or not a log at all.

    ``offset`` is the byte where reading stopped; ``readable`` how many records were read
    before it (None if not counted). The message is one line naming all three and what
    to do: ``flight.mcap: byte 81234: the file ends inside a record ...; the 5210 records
    before it were read``.
    """

    def __init__(self, path: str, offset: int, reason: str, *, readable: int | None = None) -> None:
        self.path = str(path)
        self.offset = offset
        self.reason = " ".join(str(reason).split())  # one line
        self.readable = readable
        if readable is None:
            todo = "check that this is an MCAP log written by uav-energy"
        elif readable == 0:
            todo = "no records could be read; check that this is an MCAP log written by uav-energy"
        else:
            todo = f"the {readable} records before it were read and can be used as they are"
        super().__init__(
            f"{self.path}: byte {offset}: {self.reason}; {todo}",
            hint="a log cut short (writer killed, disk full) keeps everything up to its last flush",
        )
