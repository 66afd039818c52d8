"""What the two hobby-servo controllers (Maestro, SSC-32) share on the simulated bus.

Both are byte-stream parsers with no packet timeout (a command waits for its remaining bytes as
long as it takes, as the boards do), both own an array of output channels that the hobby servos
(`firmware_sim.hobby.HobbyServo`) follow, and a power cycle gives them fresh channels.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from firmware_sim.family import SimFirmware
from firmware_sim.hobby import HobbyServo, check_models
from firmware_sim.servo import SimContext, SimServo, SimServoSpec
from firmware_sim.wire import Wire


class HobbyController:
    """Base of `MaestroFirmware` and `Ssc32Firmware`."""

    def __init__(self, ctx: SimContext, wire: Wire) -> None:
        self.ctx = ctx
        self.wire = wire
        self.servos: dict[int, object] = {}    # channel -> the HobbyServo plugged into it (set by the simulator)
        self.packets = 0                       # commands (Maestro) or lines (SSC-32) understood

    def _replace_channels(self, channels: Sequence[object]) -> None:
        """Power cycle: new channel state, with every plugged-in servo following its new channel."""
        self.channels = list(channels)
        for ch, servo in self.servos.items():
            servo.channel = self.channels[ch]          # type: ignore[attr-defined]
        self.ctx.trace.record(self.ctx.now(), -1, "brownout", 0)

    def partial_deadline(self) -> float | None:
        """Never: a half-received command waits for the rest as long as it takes."""
        return None

    def drop_partial(self) -> None:
        """Nothing to drop (see `partial_deadline`)."""


class HobbySim(SimFirmware):
    """A hobby-servo controller as a family's simulated device: `controller(ctx, wire, starts)`
    is the board, `units_per_us` its position unit, `start_us` where a channel starts when the
    spec gives no position (None: the board's own start-up pulse, `home`)."""

    zero_is_off = True
    units_per_us: float = 1.0
    home: int = 0

    def controller(self, ctx: SimContext, wire: Wire, starts: dict[int, int]) -> HobbyController:
        raise NotImplementedError

    def check(self, specs: Sequence[SimServoSpec], protocol: int | None, baud: int) -> int:
        check_models(specs, ", maestro-channel, ssc32-channel")
        return 0

    def reach(self, spec: SimServoSpec) -> tuple[int, int] | None:
        """The 500-2500 us pulse range (0, pulses off, is allowed as well: `zero_is_off`)."""
        scale = int(self.units_per_us)
        return 500 * scale, 2500 * scale

    def build(self, ctx: SimContext, wire: Wire, specs: Sequence[SimServoSpec], baud: int,
              protocol: int) -> tuple[Any, dict[int, SimServo]]:
        starts = {s.id: (self.home if s.position is None else s.position) for s in specs}
        device = self.controller(ctx, wire, starts)
        servos: dict[int, SimServo] = {}
        for spec in specs:
            servos[spec.id] = HobbyServo(ctx, spec, device.channels[spec.id], self.units_per_us)
        device.servos = servos
        return device, servos

    def brownout(self, device: Any, servos: dict[int, SimServo], ctx: SimContext, now: float) -> None:
        device.reset()
