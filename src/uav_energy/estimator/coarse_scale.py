"""A first coarse scale of the motor current, before the current filter learns (issue 18).

The filter's prior is the profile with a 25% common-scale sigma: a vehicle whose motors draw
a quarter of the profile's (the real ArduPilot quad) or a fifth (the Betaflight quad) is
far outside it, and every second the model draws 5x the measured current is charge the
packs lose for good (a 25 s Betaflight flight: the first 2 s at the profile's current are
a quarter of what it measured in all). So, from the first segment in which all rotors turn
(half a window, :mod:`.current_window`), the measured motor current over the profile's
(the avionics and the comm load taken off) is taken as the scale to start from, as long as
the median of those ratios is beyond ``BEYOND`` (a factor 2 either way: ~2.8 sigmas of
the prior's common scale; within it the filter gets there alone) and within ``RANGE`` (a
current under a fiftieth of the model's is more likely a sensor that reads nothing).
Each new segment updates the median; the windows in which the rotors turn wait meanwhile,
and go to the filter, in order, once ``SEGMENTS`` segments decided the scale (or
``HOLD`` windows waited). When the first such window comes while the median is within
``BEYOND``, nothing waits: the filter learns from it at once (every second without the
learnt avionics current cost the PX4 log 20 As).
"""

from __future__ import annotations

from uav_energy.estimator.current_window import CurrentWindow, Segment

SEGMENTS = 6
"""Segments (all rotors turning) that decide the scale: ~3 s of flight."""
HOLD = 30
"""Windows waiting at most (a flight that never turns all rotors steadily)."""
BEYOND = 2.0
RANGE = (0.02, 50.0)


def median(values: list[float]) -> float:
    v = sorted(values)
    k = len(v) // 2
    return v[k] if len(v) % 2 else 0.5 * (v[k - 1] + v[k])


class CoarseScale:
    """The provisional scale from the segments so far, and the windows held meanwhile."""

    def __init__(self) -> None:
        self.ratios: list[float] = []
        self.held: list[CurrentWindow] = []
        self.decided = False

    def segment(self, seg: Segment, rotors: int, profile_motor_a: float, other_a: float) -> None:
        """A closed segment, with the profile's motor current over it (the paper's
        accounting) and what else the battery feeds (avionics, comm)."""
        if self.decided or seg.intervals == 0 or seg.regressors[0] < rotors - 0.5:
            return
        if profile_motor_a > 0.0:
            self.ratios.append((seg.measured_a - other_a) / profile_motor_a)

    @property
    def median(self) -> float | None:
        return median(self.ratios) if self.ratios else None

    def scale(self) -> float:
        """The scale to start from now: the median ratio when it is beyond ``BEYOND`` and
        within ``RANGE``, else 1 (the profile)."""
        m = self.median
        if m is None or not (m > BEYOND or m < 1.0 / BEYOND):
            return 1.0
        return m if RANGE[0] <= m <= RANGE[1] else 1.0

    def hold(self, w: CurrentWindow) -> bool:
        """Hold a window until the scale is decided. Not held: with the rotors at rest and
        nothing held (it teaches only the avionics); and the first window in which they
        turn while the segments so far say the profile is within ``BEYOND`` (the filter
        learns from it at once, and the scale is decided: the profile's). True when held."""
        if self.decided or (not self.held and w.regressors[0] <= 0.0):
            return False
        if not self.held and self.scale() == 1.0:
            self.decided = True
            return False
        self.held.append(w)
        return True

    @property
    def ready(self) -> bool:
        return not self.decided and (len(self.ratios) >= SEGMENTS or len(self.held) >= HOLD)

    def decide(self) -> list[CurrentWindow]:
        """The windows held, in order; from now on none is."""
        self.decided = True
        held, self.held = self.held, []
        return held

    def note(self, scale: float) -> str | None:
        m = self.median
        if scale != 1.0:
            return (
                f"current model started at {scale:.2f} x the profile's motor current "
                f"(the median of {len(self.ratios)} half-windows)"
            )
        if m is not None and (m > BEYOND or m < 1.0 / BEYOND):
            return (
                f"the measured motor current is {m:.2f} x the profile's: not taken as a "
                "scale (a sensor that reads nothing, or another vehicle's profile?)"
            )
        return None
