"""MAV_CMD_DO_JUMP (177) followed: mission items in the order they are flown.

A DO_JUMP (param1: the seq of the item to jump to, param2: the repeat count) sends the
mission back (or forward) to its target its repeat count times; then it is passed by. As
ArduPilot's AP_Mission counts them, each jump keeps its own count for the whole mission: an
inner loop that an outer jump flies over again is not repeated again (``jump_times_run`` is
not reset). A repeat count of -1 (ArduPilot's "repeat forever") would never end the mission
and is refused, as are a target that is no item of the mission (home, item 0, included)
and expansions past :data:`MAX_EXPANDED_ITEMS` items.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Protocol, TypeVar

from uav_energy.errors import MissionError
from uav_energy.missions.command_names import command_name
from uav_energy.missions.items import MAV_CMD_DO_JUMP

MAX_EXPANDED_ITEMS = 10_000
"""Items flown, jumps followed, at most: 200 laps of a 48-waypoint survey."""


class _Item(Protocol):
    """What a jump needs of an item (:class:`~uav_energy.missions.commands.GeoItem`)."""

    @property
    def seq(self) -> int: ...
    @property
    def command(self) -> int: ...
    @property
    def param1(self) -> float: ...
    @property
    def param2(self) -> float: ...


T = TypeVar("T", bound=_Item)


def _times(n: int) -> str:
    return "once" if n == 1 else f"{n} times"


def _whole(value: float) -> int | None:
    return int(value) if math.isfinite(value) and value == int(value) else None


def expand_jumps(
    items: Sequence[T], fail: Callable[[T, str, str], MissionError]
) -> tuple[list[T], list[str]]:
    """``items`` in the order flown, each DO_JUMP followed (see the module docstring); a
    note for each jump. ``fail(item, reason, key)`` builds the error naming an item."""
    index_of = {it.seq: i for i, it in enumerate(items)}
    plans: dict[int, tuple[int, int]] = {}
    for i, it in enumerate(items):
        if it.command != MAV_CMD_DO_JUMP:
            continue
        target = _whole(it.param1)
        if target is None or target not in index_of:
            seqs = f"{items[0].seq}..{items[-1].seq}"
            raise fail(
                it, f"jumps to no item {it.param1:g} (the mission's items: {seqs})", "param1"
            )
        repeats = _whole(it.param2)
        if repeats == -1:
            raise fail(
                it,
                "repeats forever (param2 = -1): the mission would never end; give a repeat count",
                "param2",
            )
        if repeats is None or repeats < 0:
            raise fail(
                it, f"the repeat count must be a whole number >= 0, got {it.param2!r}", "param2"
            )
        plans[i] = (index_of[target], repeats)
    if not plans:
        return list(items), []
    flown: list[T] = []
    runs: dict[int, int] = {}
    visits = 0
    pc = 0
    while pc < len(items):
        visits += 1
        if visits > MAX_EXPANDED_ITEMS:
            culprit = max(plans, key=lambda i: runs.get(i, 0))
            raise fail(
                items[culprit],
                f"the jumps expand the mission to more than {MAX_EXPANDED_ITEMS} items; "
                "give fewer repeats",
                "param2",
            )
        it = items[pc]
        if pc not in plans:
            flown.append(it)
            pc += 1
            continue
        target_index, repeats = plans[pc]
        if runs.get(pc, 0) < repeats:
            runs[pc] = runs.get(pc, 0) + 1
            pc = target_index
        else:
            pc += 1
    notes = []
    for i, (t, _) in plans.items():
        way = "back" if t < i else "on"
        notes.append(
            f"item {items[i].seq} ({command_name(MAV_CMD_DO_JUMP)}): followed, {way} to item "
            f"{items[t].seq} {_times(runs.get(i, 0))}"
        )
    return flown, notes
