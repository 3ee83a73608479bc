"""The logs a batch reads: files, folders (recursive) and globs, each log once.

- A file named on the command line is read whatever its name: a file that is not a log
  becomes an error row (the batch says why, and goes on).
- Inside a folder or through a glob, only the names of the log kinds the project reads
  are taken (``.mcap .ulg .bin .tlog .bbl .bfl``, and ``.txt`` that starts like a
  Betaflight blackbox log); every other file is skipped, and counted by extension.
- One file reached twice (a folder and a file in it, a symlink) is read once; two files
  with the same bytes (a copy) are one flight, read once (by content hash).
"""

from __future__ import annotations

import glob
import hashlib
import os
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from uav_energy.errors import InputError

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


def is_url(text: str) -> bool:
    return "://" in text


def _is_blackbox_text(path: Path) -> bool:
    from uav_energy.importers import BLACKBOX_MAGIC

    try:
        with open(path, "rb") as f:
            return f.read(len(BLACKBOX_MAGIC)) == BLACKBOX_MAGIC
    except OSError:
        return False


def _is_log_name(path: Path) -> bool:
    suffix = path.suffix.lower()
    return suffix in LOG_SUFFIXES or (suffix == TEXT_SUFFIX and _is_blackbox_text(path))


def _walk(folder: Path) -> list[Path]:
    out: list[Path] = []
    for root, dirs, files in os.walk(folder, followlinks=False):
        dirs.sort()
        out.extend(Path(root) / name for name in sorted(files))
    return out


def candidates(paths: Sequence[str]) -> tuple[list[Path], Counter[str]]:
    """Every file the PATHs name, in order (duplicates kept), and the non-logs skipped."""
    found: list[Path] = []
    skipped: Counter[str] = Counter()

    def take(p: Path) -> None:
        if _is_log_name(p):
            found.append(p)
        else:
            skipped[p.suffix.lower() or "(none)"] += 1

    for given in paths:
        if is_url(given):
            raise InputError(
                f"{given}: batch reads logs from the file system only (an fsspec URL is not "
                "read yet)",
                hint="mount the storage (e.g. s3fs, a shared file system) and give the path",
            )
        p = Path(given)
        if p.is_file():
            found.append(p)  # named: read whatever its name (a non-log is an error row)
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
                    take(m)
        elif p.exists():
            raise InputError(f"{given}: not a file or a folder (a device, a pipe, a socket)")
        else:
            raise InputError(f"{given}: no such file or folder", hint="give logs, folders or globs")
    return found, skipped


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            digest.update(chunk)
    return digest.hexdigest()


def collect(
    found: Sequence[Path],
    skipped: Counter[str] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Inputs:
    """The logs to read of the :func:`candidates` found (see the module), each with the
    sha256 of its bytes."""
    seen_files: set[str] = set()
    seen_hashes: set[str] = set()
    logs: list[LogInput] = []
    duplicates = 0
    for i, p in enumerate(found):
        if progress is not None:
            progress(i, len(found))
        real = os.path.realpath(p)
        if real in seen_files:
            duplicates += 1
            continue
        seen_files.add(real)
        try:
            digest = sha256_of(p)
        except OSError as exc:
            where = os.path.abspath(p)
            logs.append(LogInput(where, None, f"{where}: cannot read the log: {exc.strerror}"))
            continue
        if digest in seen_hashes:
            duplicates += 1
            continue
        seen_hashes.add(digest)
        logs.append(LogInput(os.path.abspath(p), digest))
    return Inputs(tuple(logs), dict(skipped or {}), duplicates)
