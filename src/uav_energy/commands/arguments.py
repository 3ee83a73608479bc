"""The one validation of the numeric options of every command, and the parser that
reports a bad argument in one line.

Each numeric option is declared with :func:`number` or :func:`integer` as its argparse
``type``: a value that is not a number, not finite, or out of range is refused before any
work with the same message shape everywhere::

    uav-energy: error: argument --speed: must be a finite number >= 0, got 'nan' (hint: see uav-energy replay --help)

(the shape of every error line of the CLI: ``uav-energy: error: what (hint: what to do)``).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import NoReturn


def _text(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(x)


def _bounds(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    parts = []
    if lo is not None:
        parts.append(f"{'>' if lo_open else '>='} {_text(lo)}")
    if hi is not None:
        parts.append(f"{'<' if hi_open else '<='} {_text(hi)}")
    return " and ".join(parts)


def number(
    lo: float | None = None,
    hi: float | None = None,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
) -> Callable[[str], float]:
    """An argparse ``type``: a finite float within the bounds (open or closed)."""
    rule = _bounds(lo, hi, lo_open, hi_open)
    what = "a finite number" + (f" {rule}" if rule else "") + (f" ({unit})" if unit else "")

    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            x = math.nan
        ok = math.isfinite(x)
        if ok and lo is not None:
            ok = x > lo if lo_open else x >= lo
        if ok and hi is not None:
            ok = x < hi if hi_open else x <= hi
        if not ok:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return x

    parse.__name__ = "number"
    return parse


def integer(lo: int | None = None, hi: int | None = None) -> Callable[[str], int]:
    """An argparse ``type``: a whole number within ``[lo, hi]``."""
    rule = _bounds(lo, hi, False, False)
    what = "a whole number" + (f" {rule}" if rule else "")

    def parse(text: str) -> int:
        try:
            x = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        if (lo is not None and x < lo) or (hi is not None and x > hi):
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}")
        return x

    parse.__name__ = "integer"
    return parse


# the options several commands share, declared once
POLE_PAIRS = integer(1, 100)
"""ESC electrical rpm per mechanical rpm: 1 (already mechanical) to 100."""
SYSTEM_ID = integer(1, 255)
PACKS = integer(1, 16)
"""Packs a vehicle flies on (the simulator's and the monitor's --packs)."""
SEED = integer(0, 2**32 - 1)
FLIGHT = integer(1, 100_000)
"""One flight of a log file holding several (a Betaflight blackbox file), 1-based."""
FLIGHT_HELP = (
    "which flight of a Betaflight blackbox file holding several (1-based; default: the longest)"
)
FIELD_MAP_HELP = (
    "a TOML field map: which field of which of the log's own topics holds the battery, "
    'rotor speeds, motor commands, position (a ULog; docs/importers.md, "Field maps")'
)
MAX_SECONDS = 1e7
"""About four months: longer than any flight, short enough that nothing overflows."""
SECONDS_POSITIVE = number(0, MAX_SECONDS, lo_open=True, unit="s")
SECONDS = number(0, MAX_SECONDS, unit="s")


_SPEED_RANGE = number(1e-3, 1e6)


def _speed_factor(text: str) -> float:
    try:
        if float(text) == 0.0:
            return 0.0
    except ValueError:
        pass
    try:
        return _SPEED_RANGE(text)
    except argparse.ArgumentTypeError:
        raise argparse.ArgumentTypeError(
            f"must be 0 (as fast as possible) or a finite number >= 0.001 and <= 1000000, "
            f"got {text!r}"
        ) from None


SPEED_FACTOR = _speed_factor
"""x real time, 0.001 to 1e6; 0 = as fast as possible (a slower replay would wait hours
between two frames)."""
PROBABILITY = number(0, 1)


def nonempty(text: str) -> str:
    """An argparse ``type`` for a name that must be given (a folder, an address)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must not be empty")
    return text


def refuse(parser_prog: str, message: str) -> NoReturn:
    """One line on stderr, exit code 2: what a bad argument gets."""
    from uav_energy.errors import one_line

    line = f"uav-energy: error: {message} (hint: see {parser_prog} --help)"
    print(one_line(line), file=sys.stderr)
    raise SystemExit(2)


class OneLineParser(argparse.ArgumentParser):
    """argparse, with a bad argument reported in one line (no usage block) and exit 2.
    Subcommand parsers are of the same class (argparse makes them from their parent's)."""

    def error(self, message: str) -> NoReturn:
        refuse(self.prog, " ".join(message.split()))


__all__ = [
    "FIELD_MAP_HELP",
    "FLIGHT",
    "FLIGHT_HELP",
    "PACKS",
    "POLE_PAIRS",
    "PROBABILITY",
    "SECONDS",
    "SECONDS_POSITIVE",
    "SEED",
    "SPEED_FACTOR",
    "SYSTEM_ID",
    "OneLineParser",
    "integer",
    "number",
    "refuse",
]


def file_path(text: str) -> Path:
    """A file argument: refused when empty or blank (``-o ''`` would name the current
    folder) or when it names no file at all (``/``, ``.``, ``..``)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty file name (give the name of a file)")
    path = Path(text)
    if path.name in ("", ".", ".."):
        raise argparse.ArgumentTypeError(f"{text!r} names a folder, not a file")
    return path
