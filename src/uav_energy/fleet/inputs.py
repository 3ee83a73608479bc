"""The logs a batch reads: files, folders (recursive) and globs, each log once.

- A file named on the command line is read whatever its name: a file that is not a log
  becomes an error row (the batch says why, and goes on).
- Inside a folder or through a glob, only the names of the log kinds the project reads
  are taken (``.mcap .ulg .bin .tlog .bbl .bfl``, and ``.txt`` that starts like a
  Betaflight blackbox log); every other file is skipped, and counted by extension.
- One file reached twice (a folder and a file in it, a symlink) is read once; two files
  with the same bytes (a copy) are one flight, read once (by content hash).
- A PATH may be an fsspec URL (``s3://bucket/logs/``): file, folder or glob alike
  (:mod:`uav_energy.fleet.remote`).
"""

from __future__ import annotations

import glob
import hashlib
import os
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from uav_energy.errors import InputError, one_line
from uav_energy.fleet import remote

LOG_SUFFIXES = frozenset({".mcap", ".ulg", ".bin", ".tlog", ".bbl", ".bfl"})
TEXT_SUFFIX = ".txt"
_GLOB_CHARS = frozenset("*?[")
_CHUNK = 1 << 20


@dataclass(frozen=True)
class LogInput:
    path: str
    """Absolute (links not followed): a worker elsewhere, in another folder, opens it."""
    sha256: str | None
    """None: the file could not be read (its row says why)."""
    read_error: str | None = None


@dataclass(frozen=True)
class Inputs:
    logs: tuple[LogInput, ...]
    skipped: dict[str, int] = field(default_factory=dict)
    """Files inside folders or globs that are not logs, by extension ("(none)": no suffix)."""
    duplicates: int = 0
    """Files left out because another one given has the same bytes (or is the same file)."""

    def skipped_line(self) -> str:
        """One line: what was left out, or ``""``."""
        parts = []
        if self.skipped:
            n = sum(self.skipped.values())
            kinds = ", ".join(f"{k} {v}" for k, v in sorted(self.skipped.items()))
            parts.append(f"{n} file{'s' if n > 1 else ''} not logs skipped ({kinds})")
        if self.duplicates:
            parts.append(
                f"{self.duplicates} duplicate{'s' if self.duplicates > 1 else ''} left out "
                "(the same bytes as another log given)"
            )
        return "; ".join(parts)


def is_glob(text: str) -> bool:
    return any(c in _GLOB_CHARS for c in text)


def _is_blackbox_text(path: str) -> bool:
    from uav_energy.importers import BLACKBOX_MAGIC

    try:
        if remote.is_url(path):
            head = next(remote.chunks(path, len(BLACKBOX_MAGIC)), b"")
        else:
            with open(path, "rb") as f:
                head = f.read(len(BLACKBOX_MAGIC))
    except (OSError, InputError):
        return False
    return head == BLACKBOX_MAGIC


def _suffix(path: str) -> str:
    return remote.suffix(path) if remote.is_url(path) else Path(path).suffix.lower()


def _is_log_name(path: str) -> bool:
    suffix = _suffix(path)
    return suffix in LOG_SUFFIXES or (suffix == TEXT_SUFFIX and _is_blackbox_text(path))


def _walk(folder: Path) -> list[str]:
    out: list[str] = []
    for root, dirs, files in os.walk(folder, followlinks=False):
        dirs.sort()
        out.extend(str(Path(root) / name) for name in sorted(files))
    return out


def candidates(paths: Sequence[str]) -> tuple[list[str], Counter[str]]:
    """Every file the PATHs name (local paths, fsspec URLs), in order (duplicates kept),
    and the non-logs skipped."""
    found: list[str] = []
    skipped: Counter[str] = Counter()

    def take(p: str) -> None:
        if _is_log_name(p):
            found.append(p)
        else:
            skipped[_suffix(p) or "(none)"] += 1

    for given in paths:
        p = Path(given)
        if remote.is_url(given) and not p.exists():
            named, inside = remote.listing(given)
            found += named
            for f in inside:
                take(f)
        elif p.is_file():
            found.append(given)  # named: read whatever its name (a non-log is an error row)
        elif p.is_dir():
            for f in _walk(p):
                take(f)
        elif is_glob(given):
            matches = sorted(glob.glob(given, recursive=True))
            if not matches:
                raise InputError(f"{given}: no file matches", hint="check the pattern")
            for m in map(Path, matches):
                if m.is_dir():
                    for f in _walk(m):
                        take(f)
                elif m.is_file():
                    take(str(m))
        elif p.exists():
            raise InputError(f"{given}: not a file or a folder (a device, a pipe, a socket)")
        else:
            raise InputError(f"{given}: no such file or folder", hint="give logs, folders or globs")
    return found, skipped


def sha256_of(path: str) -> str:
    digest = hashlib.sha256()
    if remote.is_url(path):
        for chunk in remote.chunks(path):
            digest.update(chunk)
        return digest.hexdigest()
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def where(path: str) -> str:
    """A URL as it is; a local path made absolute (links not followed)."""
    return path if remote.is_url(path) else os.path.abspath(path)


def collect(
    found: Sequence[str | os.PathLike[str]],
    skipped: Counter[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Inputs:
    """The logs to read of the :func:`candidates` found (see the module), each with the
    sha256 of its bytes."""
    seen_files: set[str] = set()
    seen_hashes: set[str] = set()
    logs: list[LogInput] = []
    duplicates = 0
    for i, given in enumerate(found):
        p = os.fspath(given)
        if progress is not None:
            progress(i, len(found))
        real = p if remote.is_url(p) else os.path.realpath(p)
        if real in seen_files:
            duplicates += 1
            continue
        seen_files.add(real)
        try:
            digest = sha256_of(p)
        except OSError as exc:
            why = exc.strerror or one_line(str(exc))
            logs.append(LogInput(where(p), None, f"{where(p)}: cannot read the log: {why}"))
            continue
        except InputError as exc:
            logs.append(LogInput(where(p), None, str(exc)))
            continue
        if digest in seen_hashes:
            duplicates += 1
            continue
        seen_hashes.add(digest)
        logs.append(LogInput(where(p), digest))
    return Inputs(tuple(logs), dict(skipped or {}), duplicates)
