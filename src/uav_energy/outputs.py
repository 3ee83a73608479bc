"""The one output guard: every file a command writes goes through here.

Two rules keep a user's data safe:

1. **Before any work**, :func:`check_outputs` refuses an output that is one of the run's
   inputs (the real file behind symlinks and hard links: same device and inode), two
   outputs that are the same file, a directory given as a file, a folder that does not
   exist or in which no file can be made (tried: a file is made and removed), and a
   read-only file. One line, exit code 2.
2. **While writing**, a :class:`PendingFile` writes beside the target under a temporary
   name (``flight.partial-<pid>.mcap``: the extension kept, so tools read it as what it
   is) and renames it over the target only when the file is complete. A failure leaves
   the target as it was; a kill leaves the temporary file, which holds what was flushed
   (an MCAP log's flushed prefix reads back).

A symlinked target is written through: the file it points to is replaced, the link kept.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Mapping
from pathlib import Path

from uav_energy.errors import InputError

PARTIAL_TAG = ".partial-"


class OutputError(InputError):
    """An output cannot be written where asked (it is an input, a directory, in a folder
    that does not exist or is not writable)."""

    exit_code = 2


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        st = os.stat(path)  # follows symlinks: the file behind them
    except OSError:
        return None
    return st.st_dev, st.st_ino


def check_distinct_inputs(label: str, paths: Iterable[str | os.PathLike[str]]) -> None:
    """Refuse, in one line, the same file given twice (by name, a link or another path):
    a fit that counts one flight twice is sure of what it saw once."""
    seen: dict[tuple[int, int], str] = {}
    for p in paths:
        ident = _identity(Path(p))
        if ident is None:
            continue
        if ident in seen:
            raise InputError(
                f"{label}: {os.fspath(p)} is the same file as {seen[ident]}",
                hint="give each log once",
            )
        seen[ident] = os.fspath(p)


def real_path(path: str | os.PathLike[str]) -> Path:
    """The file a path names once every symlink on the way is followed."""
    return Path(os.path.realpath(os.fspath(path)))


def check_outputs(
    outputs: Mapping[str, str | os.PathLike[str] | None],
    inputs: Iterable[str | os.PathLike[str] | None] = (),
    *,
    folders: Mapping[str, str | os.PathLike[str] | None] | None = None,
) -> None:
    """Refuse, with one line, any output that cannot be written safely (see the module).

    ``outputs`` maps how the user named each output (``"--export"``) to its file path;
    ``inputs`` are every file the run reads (paths that do not name a file are ignored: a
    built-in mission name, say). ``folders`` are output folders (``paper --figures DIR``):
    created if missing when their parent folder exists; every file later written into them
    goes through :func:`check_outputs` again by the writer."""
    seen_inputs: dict[tuple[int, int], str] = {}
    for p in inputs:
        if p is None:
            continue
        ident = _identity(Path(p))
        if ident is not None and Path(p).is_file():
            seen_inputs.setdefault(ident, os.fspath(p))
    claimed: dict[Path, str] = {}
    for label, given in outputs.items():
        if given is None:
            continue
        path = Path(given)
        where = f"{label} {path}"
        try:
            real = real_path(path)
            is_dir, exists = real.is_dir(), real.exists()
            is_file = real.is_file()
        except OSError as exc:  # a name too long, a loop of links
            raise OutputError(f"{where}: cannot be used as a file name: {exc.strerror}") from None
        if is_dir:
            raise OutputError(
                f"{where}: is a directory, not a file", hint="give a file name inside it"
            )
        if exists and not is_file:
            raise OutputError(
                f"{where}: is not a regular file (a device, a pipe, a socket); it is left as it is",
                hint="give the name of a file",
            )
        ident = _identity(real)
        if ident is not None and ident in seen_inputs:
            raise OutputError(
                f"{where}: is the input {seen_inputs[ident]} (the same file); writing it "
                "would destroy the input",
                hint="give another output name",
            )
        other = claimed.get(real)
        if other is not None:
            raise OutputError(f"{where}: is also the output {other}; give each output its own name")
        claimed[real] = where
        _check_folder(where, real.parent)
        if ident is not None and not os.access(real, os.W_OK):
            raise OutputError(f"{where}: the file exists and is read-only; it is left as it is")
    for label, given in (folders or {}).items():
        if given is None:
            continue
        folder = real_path(given)
        where = f"{label} {given}"
        if folder.exists() and not folder.is_dir():
            raise OutputError(f"{where}: is a file, not a folder", hint="give a folder")
        _check_folder(where, folder if folder.exists() else folder.parent)


FIGURE_FORMATS = (".png", ".svg", ".pdf", ".jpg", ".jpeg")


def check_figure_name(label: str, path: str | os.PathLike[str]) -> None:
    """A figure's file name must say a format the plotting library writes."""
    suffix = Path(path).suffix.lower()
    if suffix not in FIGURE_FORMATS:
        raise OutputError(
            f"{label} {path}: a figure is written as {', '.join(FIGURE_FORMATS)}, not "
            f"{suffix or 'a name without an extension'}",
            hint="give e.g. fit.png",
        )


def _check_folder(where: str, folder: Path) -> None:
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{where}: {folder} is a file, not a folder", hint="give another path")
    if not folder.is_dir():
        raise OutputError(
            f"{where}: the folder {folder} does not exist", hint="create it, or give another path"
        )
    refused = _cannot_create_in(folder)
    if refused is not None:
        raise OutputError(
            f"{where}: the folder {folder} is not writable (no file can be made in it: {refused})",
            hint="give another path",
        )


PROBE_PREFIX = ".uav-energy-probe-"


def _cannot_create_in(folder: Path) -> str | None:
    """Why no file can be made in ``folder`` (None when one can): a file is made there
    under a fresh name and removed at once. ``os.access`` answers from permission bits and
    mount flags, which a pseudo-filesystem (/proc for root), a network filesystem mapping
    root to nobody or a security module can contradict; making a file cannot be fooled."""
    try:
        fd, name = tempfile.mkstemp(prefix=PROBE_PREFIX, dir=folder)  # O_EXCL: a new file
    except OSError as exc:
        return exc.strerror or type(exc).__name__
    os.close(fd)
    with contextlib.suppress(OSError):
        os.unlink(name)
    return None


class PendingFile:
    """An output written beside its target under a temporary name, renamed over the
    target by :meth:`commit` (a context manager commits on success, else :meth:`discard`,
    or with ``keep_on_error`` leaves the temporary file for the user, as a kill does).

    Write to :attr:`partial`; :attr:`target` is the file it becomes."""

    def __init__(self, path: str | os.PathLike[str], *, keep_on_error: bool = False) -> None:
        self.given = Path(path)
        self.target = real_path(path)
        self.keep_on_error = keep_on_error
        stem, suffix = self.target.stem, self.target.suffix
        n, pid = 0, os.getpid()
        while True:
            tag = f"{PARTIAL_TAG}{pid}" + (f"-{n}" if n else "")
            candidate = self.target.with_name(f"{stem}{tag}{suffix}")
            if not os.path.lexists(candidate):
                break
            n += 1  # a file left by an earlier run killed with the same pid: keep it
        self.partial = candidate
        self.done = False

    def __enter__(self) -> PendingFile:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *_: object) -> None:
        if exc_type is None:
            self.commit()
        elif self.keep_on_error:
            self.done = True  # the user's to look at: a log's finished or flushed part
        else:
            self.discard()

    def commit(self) -> Path:
        """Rename the finished temporary file over the target (atomic on one filesystem)."""
        if not self.done:
            self.done = True
            try:
                os.replace(self.partial, self.target)
            except OSError as exc:
                raise OutputError(
                    f"{self.given}: cannot put the finished output in place: {exc.strerror}; "
                    f"it is kept as {self.partial}"
                ) from None
        return self.target

    def discard(self) -> None:
        """Remove the temporary file; the target is left as it was."""
        self.done = True
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.partial)


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write a small text output (a profile) through a :class:`PendingFile`."""
    try:
        with PendingFile(path) as out:
            out.partial.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise OutputError(f"{path}: cannot write: {exc.strerror}") from None
    return out.target


def save_figure(fig: object, path: str | os.PathLike[str], **kwargs: object) -> Path:
    """``fig.savefig`` through a :class:`PendingFile` (the format from the target's
    extension, PNG when it has none)."""
    target = Path(path)
    fmt = target.suffix.lstrip(".").lower() or "png"
    try:
        with PendingFile(path) as out:
            fig.savefig(out.partial, format=fmt, **kwargs)  # type: ignore[attr-defined]
    except OSError as exc:
        raise OutputError(f"{path}: cannot write the figure: {exc.strerror}") from None
    except ValueError as exc:  # matplotlib: an unknown format
        raise OutputError(
            f"{path}: cannot write the figure: {exc}", hint="give a .png file"
        ) from None
    return out.target


__all__ = [
    "OutputError",
    "PendingFile",
    "check_outputs",
    "real_path",
    "save_figure",
    "write_text",
]
