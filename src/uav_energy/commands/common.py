"""Helpers shared by subcommands: profiles, missions, signals, progress lines."""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uav_energy.commands.arguments import FIELD_MAP_HELP, file_path
from uav_energy.errors import one_line
from uav_energy.model.params import PHANTOM2_E300, VehicleParams
from uav_energy.profile_file import load_profile

if TYPE_CHECKING:
    from uav_energy.importers.field_map import FieldMap


def add_profile_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--profile", metavar="FILE.toml", help="vehicle profile overriding Table I")


def vehicle_from(args: argparse.Namespace) -> VehicleParams:
    """The ``--profile`` (else the preset); a profile calibrate judged not physical says so
    on stderr (its ``# calibrate warned:`` lines) each time it is used."""
    path = getattr(args, "profile", None)
    if not path:
        return PHANTOM2_E300
    vehicle = load_profile(path)
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            warned = [ln for ln in f if ln.startswith("# calibrate warned:")]
    except OSError:
        warned = []
    if warned:
        first = warned[0].split(":", 1)[1].strip()
        print(
            one_line(
                f"uav-energy: warning: --profile {path}: calibrate judged it not physical "
                f"({len(warned)} warning{'s' if len(warned) > 1 else ''}; first: {first})"
            ),
            file=sys.stderr,
        )
    return vehicle


def add_field_map_arg(p: argparse.ArgumentParser) -> None:
    """``--field-map FILE.toml``, on every command that imports a log."""
    p.add_argument(
        "--field-map", type=file_path, default=None, metavar="FILE.toml", help=FIELD_MAP_HELP
    )


def field_map_from(args: argparse.Namespace) -> FieldMap | None:
    """The checked ``--field-map``, read before any work (a bad map is one line), or None."""
    if getattr(args, "field_map", None) is None:
        return None
    from uav_energy.importers.field_map import load_field_map

    return load_field_map(args.field_map)


def interactive() -> bool:
    """A terminal on both ends: the dashboard can run (else commands go headless)."""
    return sys.stdin.isatty() and sys.stdout.isatty()


def install_stop_handlers() -> threading.Event:
    """SIGINT/SIGTERM set an event that loops check at a safe point (so writers finish their
    files between records, never in the middle of one); a second signal exits at once."""
    stop = threading.Event()
    asked = [False]

    def _handler(signum: int, _frame: Any) -> None:
        if asked[0] or stop.is_set():
            raise SystemExit(128 + signum)
        asked[0] = True
        # Event.set takes the event's lock, which this very thread may hold (the signal can
        # arrive inside Event.wait, a paced replay's sleep): a deadlock if set here. Set it
        # from another thread, which takes the lock once the wait lets it go.
        threading.Thread(target=stop.set, name="stop-on-signal", daemon=True).start()

    signal.signal(signal.SIGTERM, _handler)
    signal.signal(signal.SIGINT, _handler)
    return stop


class Progress:
    """One updating line on a terminal; occasional plain lines otherwise."""

    def __init__(self, enabled: bool = True, stream: Any = None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last_plain = -1e9

    def update(
        self, text: str, t: float = 0.0, plain_every: float = 30.0, *, final: bool = False
    ) -> None:
        """Show ``text``; off a terminal, a line only every ``plain_every`` of ``t``, and
        always for the ``final`` state (a bar that reached its end says so)."""
        if not self.enabled:
            return
        if self.tty:
            self.stream.write("\r\x1b[2K" + text)
            self.stream.flush()
        elif final or t - self._last_plain >= plain_every:
            self._last_plain = t
            self.stream.write(text + "\n")
            self.stream.flush()

    def done(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()


def write_learnt_profile(path: Path, monitor: Any) -> None:
    """``--profile-out``: the vehicle the monitor learnt, as a profile ``--profile`` loads
    (the profile itself, renamed, with ``--adapt off``)."""
    from uav_energy.outputs import write_text
    from uav_energy.profile_file import dumps_profile

    write_text(path, dumps_profile(monitor.adaptation.vehicle(latest=True)))
    print(f"wrote the learnt vehicle to {path}", file=sys.stderr)
