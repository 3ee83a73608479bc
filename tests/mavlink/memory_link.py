"""An in-memory MAVLink bus for protocol tests, with a simulated clock.

Every endpoint owns a pymavlink ``MAVLink`` object: what it sends is packed to bytes with
the sender's object and parsed by each receiver's ``parse_buffer``, so the wire format is
exercised. Frames reach every other endpoint (like a shared UDP bus); each copy can be
lost, duplicated or delayed (reordered) from a seeded ``random.Random``, so a run is
deterministic. The clock advances in fixed steps; each step delivers the frames due, then
calls ``tick`` on every state machine.
"""

from __future__ import annotations

import heapq
import random
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from uav_energy.mavlink.dialect import mavlink

STEP_S = 0.02


class Machine(Protocol):
    def handle(self, msg: Any, now_s: float) -> None: ...

    def tick(self, now_s: float) -> None: ...


@dataclass
class Endpoint:
    """One node on the bus; ``send`` is the callback a state machine is given."""

    bus: Bus
    mav: Any
    machine: Machine | None = None
    sent: list[Any] = field(default_factory=list)
    received: list[Any] = field(default_factory=list)
    inbox: list[tuple[int, int, bytes]] = field(default_factory=list)

    def send(self, msg: Any) -> None:
        frame = msg.pack(self.mav)
        self.mav.seq = (self.mav.seq + 1) % 256
        self.sent.append(msg)
        self.bus.transmit(self, msg, frame)

    def sent_types(self) -> list[str]:
        return [m.get_type() for m in self.sent]

    def received_of(self, kind: str) -> list[Any]:
        return [m for m in self.received if m.get_type() == kind]


Drop = Callable[[Endpoint, Endpoint, Any], bool]


class Bus:
    """Endpoints, a clock and a lossy, duplicating, reordering wire between them."""

    def __init__(
        self,
        *,
        seed: int = 0,
        loss: float = 0.0,
        duplicate: float = 0.0,
        reorder: float = 0.0,
        step_s: float = STEP_S,
    ) -> None:
        self.rng = random.Random(seed)
        self.loss = loss
        self.duplicate = duplicate
        self.reorder = reorder
        self.step_s = step_s
        self.drop: Drop | None = None  # a test's own rule: drop this frame to this endpoint?
        self.step = 0
        self.frames_lost = 0
        self.endpoints: list[Endpoint] = []
        self._order = 0

    @property
    def now_s(self) -> float:
        return self.step * self.step_s

    def attach(self, system_id: int, component_id: int) -> Endpoint:
        endpoint = Endpoint(
            self, mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        )
        self.endpoints.append(endpoint)
        return endpoint

    def transmit(self, source: Endpoint, msg: Any, frame: bytes) -> None:
        for endpoint in self.endpoints:
            if endpoint is source:
                continue
            if (self.drop is not None and self.drop(source, endpoint, msg)) or (
                self.rng.random() < self.loss
            ):
                self.frames_lost += 1
                continue
            copies = 2 if self.rng.random() < self.duplicate else 1
            for _ in range(copies):
                delay = 1 + (self.rng.randint(1, 3) if self.rng.random() < self.reorder else 0)
                self._order += 1
                heapq.heappush(endpoint.inbox, (self.step + delay, self._order, frame))

    def advance(self) -> None:
        """One clock step: deliver what is due, then tick every machine."""
        self.step += 1
        now_s = self.now_s
        for endpoint in self.endpoints:
            while endpoint.inbox and endpoint.inbox[0][0] <= self.step:
                _, _, frame = heapq.heappop(endpoint.inbox)
                for msg in endpoint.mav.parse_buffer(frame) or []:
                    endpoint.received.append(msg)
                    if endpoint.machine is not None:
                        endpoint.machine.handle(msg, now_s)
        for endpoint in self.endpoints:
            if endpoint.machine is not None:
                endpoint.machine.tick(now_s)

    def run(
        self,
        until: Callable[[], bool],
        *,
        max_s: float = 60.0,
        on_step: Callable[[], None] | None = None,
    ) -> float:
        """Advance until ``until()`` holds (checked after every step); the time it took."""
        start = self.now_s
        while not until():
            if self.now_s - start > max_s:
                raise AssertionError(f"still running after {max_s} simulated seconds")
            self.advance()
            if on_step is not None:
                on_step()
        return self.now_s - start

    def settle(self, seconds: float) -> None:
        """Keep the clock running (late frames, timeouts) for ``seconds``."""
        for _ in range(round(seconds / self.step_s)):
            self.advance()
