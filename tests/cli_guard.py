"""Every CLI run in the suite goes through here: the files a command is given are hashed
before and after it, and a changed input fails the test (no command ever modifies one of
its inputs). In-process runs (:func:`main`, :func:`run_cli`) and whole processes alike:
:func:`run_process` runs one to its end, :class:`GuardedProcess` starts one (a
``subprocess.Popen``, for a test that signals or kills it) and checks once it has ended.

An input is a file the command reads, as its own parser finds it in the arguments (the log
or logs, ``--profile``, ``--mission``, ``--field-map``), plus the files given with ``inputs=``.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import signal
import subprocess
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from uav_energy.cli import main as _cli_main


def _digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def input_files(argv: Sequence[str], extra: Iterable[str | os.PathLike[str]] = ()) -> list[Path]:
    """The files the command reads (its log or logs, --profile, --mission, --field-map), as the CLI's own
    parser reads ``argv``; plus ``extra``. None when the arguments do not parse."""
    from uav_energy.cli import build_parser

    named: list[object] = []
    with contextlib.redirect_stderr(io.StringIO()), contextlib.suppress(SystemExit):
        ns, _ = build_parser().parse_known_args(list(argv))
        for key in ("log", "logs", "profile", "mission", "field_map"):
            value = getattr(ns, key, None)
            named += value if isinstance(value, list) else [value]
    out: list[Path] = []
    for x in [*named, *extra]:
        if x is None:
            continue
        p = Path(str(x))
        with contextlib.suppress(OSError, ValueError):
            if p.is_file():
                out.append(p)
    return out


class _Hashes:
    def __init__(self, files: Iterable[Path]) -> None:
        self.before = {p: (_digest(p), p.stat().st_size) for p in files}

    def check(self, what: str) -> None:
        for p, (digest, size) in self.before.items():
            assert p.exists(), f"{what}: the input {p} is gone"
            assert _digest(p) == digest, (
                f"{what}: the input {p} was modified ({size} -> {p.stat().st_size} bytes)"
            )


def main(argv: Sequence[str], *, inputs: Iterable[str | os.PathLike[str]] = ()) -> int:
    """``uav_energy.cli.main(argv)`` with every input file's hash checked after it, and
    the signal handlers a command installs put back."""
    args = [str(a) for a in argv]
    hashes = _Hashes(input_files(args, inputs))
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        rc = _cli_main(args)
    except SystemExit as exc:  # argparse (--help, a bad argument)
        rc = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)
    hashes.check("uav-energy " + " ".join(args))
    return rc


@dataclass
class Result:
    code: int
    stdout: str
    stderr: str

    @property
    def error_lines(self) -> list[str]:
        """stderr without the progress lines commands print off a terminal."""
        progress = ("replay [", "import ", "sim t=", "live t=", "live: ", "wrote ")
        return [ln for ln in self.stderr.splitlines() if ln and not ln.startswith(progress)]


def run_cli(argv: Sequence[str], *, inputs: Iterable[str | os.PathLike[str]] = ()) -> Result:
    """:func:`main` with stdout and stderr captured."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv, inputs=inputs)
    return Result(rc, out.getvalue(), err.getvalue())


def cli_arguments(cmd: Sequence[str]) -> list[str]:
    """The arguments the CLI itself is given in a process's command line: what follows
    ``-m uav_energy``, a ``uav-energy`` script, or ``python -c CODE``."""
    args = [str(a) for a in cmd]
    for i in range(len(args) - 1):
        if args[i] == "-m" and args[i + 1] == "uav_energy":
            return args[i + 2 :]
        if args[i] == "-c":
            return args[i + 2 :]
    return args[1:]  # a script: not the program itself


def run_process(
    cmd: Sequence[str], *, inputs: Iterable[str | os.PathLike[str]] = (), **kwargs: object
) -> subprocess.CompletedProcess[str]:
    """``subprocess.run(cmd, ...)`` of a ``uav-energy`` process, with its inputs' hashes
    checked after it."""
    args = [str(a) for a in cmd]
    hashes = _Hashes(input_files(cli_arguments(args), inputs))
    kwargs.setdefault("capture_output", True)
    kwargs.setdefault("text", True)
    proc = subprocess.run(args, **kwargs)  # type: ignore[call-overload]
    hashes.check(" ".join(args))
    return proc


class GuardedProcess(subprocess.Popen):  # type: ignore[type-arg]
    """``subprocess.Popen(cmd, ...)`` of a ``uav-energy`` process: its input files are
    hashed before it starts and checked once it has ended, by the first :meth:`wait`
    that sees it end (``communicate`` and leaving a ``with`` block wait too)."""

    def __init__(
        self, cmd: Sequence[str], *, inputs: Iterable[str | os.PathLike[str]] = (), **kwargs: Any
    ) -> None:
        args = [str(a) for a in cmd]
        self._hashes = _Hashes(input_files(cli_arguments(args), inputs))
        self._what = " ".join(args)
        self._checked = False
        super().__init__(args, **kwargs)

    def wait(self, timeout: float | None = None) -> int:
        code = super().wait(timeout)
        if not self._checked:
            self._checked = True
            self._hashes.check(self._what)
        return code
