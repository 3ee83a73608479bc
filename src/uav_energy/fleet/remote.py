"""Logs on object storage or any file system fsspec reads (``s3://``, ``gs://``,
``abfs://``, ``file://``, ...): the one adapter to fsspec.

A URL names a file, a folder (searched deep) or a glob, as a local path does. Its bytes are
hashed by the client as they are read, and each task copies its log into its own folder
before the import (the importers read a local file). The backend of the URL's protocol
(s3fs, gcsfs, adlfs) and its credentials must be there on the client and on every worker.
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from pathlib import Path, PurePosixPath
from typing import Any

from uav_energy.errors import InputError, one_line

_CHUNK = 1 << 20


def is_url(text: str) -> bool:
    return "://" in text


def _fs(url: str) -> tuple[Any, str]:
    try:
        import fsspec
    except ImportError:
        raise InputError(
            f"{url}: reading a URL needs fsspec (the optional extra 'fleet')",
            hint="pip install 'uav-energy[fleet]'",
        ) from None
    try:
        return fsspec.core.url_to_fs(url)
    except (ImportError, ValueError) as exc:  # an unknown protocol, its backend missing
        raise InputError(
            f"{url}: cannot be read: {one_line(str(exc))}",
            hint="install the fsspec backend of its protocol (s3fs, gcsfs, adlfs)",
        ) from None


def listing(url: str) -> tuple[list[str], list[str]]:
    """(the file the URL names, if it names one; the files of the folder or glob it
    names), as URLs."""
    fs, root = _fs(url)
    try:
        if any(c in root for c in "*?["):
            matches = sorted(fs.glob(root))
            if not matches:
                raise InputError(f"{url}: no file matches", hint="check the pattern")
            found: list[str] = []
            for m in matches:
                found += sorted(fs.find(m)) if fs.isdir(m) else [m]
            return [], [fs.unstrip_protocol(p) for p in found]
        if fs.isdir(root):
            return [], [fs.unstrip_protocol(p) for p in sorted(fs.find(root))]
        if fs.isfile(root):
            return [fs.unstrip_protocol(root)], []
    except OSError as exc:
        raise InputError(f"{url}: cannot be listed: {one_line(str(exc))}") from None
    raise InputError(f"{url}: no such file or folder", hint="give logs, folders or globs")


def suffix(url: str) -> str:
    return PurePosixPath(url.split("://", 1)[-1]).suffix.lower()


def chunks(url: str, limit: int | None = None) -> Iterator[bytes]:
    """The bytes of the file at ``url`` (its first ``limit``), a chunk at a time."""
    fs, path = _fs(url)
    with fs.open(path, "rb") as f:
        if limit is not None:
            yield f.read(limit)
            return
        while chunk := f.read(_CHUNK):
            yield chunk


def fetch(url: str, folder: Path) -> Path:
    """A copy of the file at ``url`` in ``folder`` (its name kept: the importers read the
    extension when the first bytes say nothing)."""
    fs, path = _fs(url)
    local = folder / (PurePosixPath(path).name or "log")
    try:
        with fs.open(path, "rb") as src, open(local, "wb") as dst:
            shutil.copyfileobj(src, dst, _CHUNK)
    except OSError as exc:
        raise InputError(f"{url}: cannot be read: {one_line(str(exc))}") from None
    return local
