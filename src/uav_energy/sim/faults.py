"""Link faults for testing the monitor: loss, duplication, reordering and a dropout.

Applied to outgoing frames, deterministically: the same seed and the same sequence of
frames and times give the same output. Reordering holds a frame back and releases it after
the next one (a swap of neighbours), which is how reordering shows up on a real UDP path.
"""

from __future__ import annotations

import random
from dataclasses import dataclass


@dataclass(frozen=True)
class FaultConfig:
    loss: float = 0.0
    duplicate: float = 0.0
    reorder: float = 0.0
    dropout_start_s: float | None = None
    dropout_s: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("loss", "duplicate", "reorder"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"--{name} must be a probability in [0, 1], got {p!r}")
        if self.dropout_s < 0:
            raise ValueError(f"--dropout must be >= 0 s, got {self.dropout_s!r}")

    @property
    def active(self) -> bool:
        return bool(self.loss or self.duplicate or self.reorder or self.dropout_s)


@dataclass
class FaultStats:
    offered: int = 0
    dropped: int = 0
    duplicated: int = 0
    reordered: int = 0
    dropout_dropped: int = 0


class FaultInjector:
    def __init__(self, config: FaultConfig) -> None:
        self.config = config
        self.rng = random.Random(config.seed)
        self.stats = FaultStats()
        self._held: bytes | None = None

    def in_dropout(self, t_s: float) -> bool:
        c = self.config
        return (
            c.dropout_start_s is not None
            and c.dropout_start_s <= t_s < c.dropout_start_s + c.dropout_s
        )

    def apply(self, frame: bytes, t_s: float) -> list[bytes]:
        """Frames to put on the wire now for ``frame`` offered at sim time ``t_s``."""
        c = self.config
        self.stats.offered += 1
        if self.in_dropout(t_s):
            self.stats.dropout_dropped += 1
            return []
        # draw every random number every time, so the sequence does not depend on outcomes
        r_loss, r_dup, r_reo = self.rng.random(), self.rng.random(), self.rng.random()
        if r_loss < c.loss:
            self.stats.dropped += 1
            return []
        out = [frame]
        if r_dup < c.duplicate:
            self.stats.duplicated += 1
            out.append(frame)
        if self._held is not None:
            out.append(self._held)
            self._held = None
        elif r_reo < c.reorder:
            self.stats.reordered += 1
            self._held = out.pop(0)
        return out

    def flush(self) -> list[bytes]:
        held, self._held = self._held, None
        return [] if held is None else [held]
