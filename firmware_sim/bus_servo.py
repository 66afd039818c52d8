"""What a simulated servo that keeps its own control table and drives its own motor shares,
whatever its vendor (`firmware_sim.dynamixel.servo`, `firmware_sim.feetech.servo`).

Owned here: the table's memory laid out from the model's items (`mem`, `by_address`,
`table_end`), the horn's motion model built from the model's motor facts (no-load speed,
inertia-limited acceleration, deadband), the ID read from the table, and the effort the live
registers report. How values are stored (byte order, sign), the read and write rules and the
status each protocol answers with are each family's own.
"""

from __future__ import annotations

from typing import Any

from firmware_sim.physics import Motion
from firmware_sim.servo import SimContext, SimServo, SimServoSpec


class BusServo(SimServo):
    """A servo with a control table (`items`: name -> item with `address` and `size`) and a
    model record `info` (`no_load_rpm`, `ticks_per_rev`, `max_accel_ticks_s2`, `deadband`,
    `position_max`). A subclass supplies `get` / `set` in its own encoding."""

    def __init__(self, ctx: SimContext, spec: SimServoSpec, bus_baud: int, info: Any,
                 items: dict[str, Any]) -> None:
        self.model = spec.model
        self.info = info
        self.items = items
        self.by_address: dict[int, tuple[str, Any]] = {it.address: (n, it) for n, it in items.items()}
        self.table_end = max(it.address + it.size for it in items.values())
        self.mem = bytearray(self.table_end)
        self.bus_baud = bus_baud
        start = info.position_max / 2 if spec.position is None else spec.position
        motion = Motion(start, v_max=self._no_load_speed(), a_max=info.max_accel_ticks_s2,
                        deadband=info.deadband, hard_stops=spec.hard_stops)
        super().__init__(ctx, spec, motion)

    def get(self, name: str) -> int:
        raise NotImplementedError

    def has(self, name: str) -> bool:
        return name in self.items

    @property
    def id(self) -> int:
        return self.get("ID")

    def _no_load_speed(self) -> float:
        return self.info.no_load_rpm * self.info.ticks_per_rev / 60.0

    @property
    def no_load_speed(self) -> float:
        return self._no_load_speed()

    def _effort(self) -> float:
        """Signed fraction of full effort: full against a hard stop, a little while accelerating."""
        m = self.motion
        if m.goal is None or m.frozen:
            return 0.0
        direction = 1.0 if m.goal >= m.position else -1.0
        if m.stalled:
            return direction
        return 0.1 * direction if m.moving else 0.0
