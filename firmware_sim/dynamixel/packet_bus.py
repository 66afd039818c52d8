"""What both Dynamixel protocols' device sides share: the receive buffer, the abandoned-packet rule
(`packet_device.PacketDevice`'s), and which servos hear a packet.

A packet that never completes is dropped once the line has been quiet for `PACKET_TIMEOUT_S`, as the
firmware does, so junk never wedges the bus. Every servo that hears an instruction is brought up to
the present and has its Bus Watchdog fed (`DynamixelServo.heard`).
"""

from __future__ import annotations

from firmware_sim.dynamixel.servo import DynamixelServo
from firmware_sim.packet_device import PacketDevice
from firmware_sim.wire import Wire

BROADCAST_ID = 0xFE
PACKET_TIMEOUT_S = 0.010


class PacketBus(PacketDevice):
    """Base of `Protocol1Bus` and `Protocol2Bus`: every servo on one bus, as the bus sees them."""

    packet_timeout_s = PACKET_TIMEOUT_S

    def __init__(self, servos: list[DynamixelServo], wire: Wire) -> None:
        super().__init__(wire)
        self.servos = servos
        self.arrived: float | None = None   # earliest arrival of the bytes being fed (see heard)

    @staticmethod
    def _reply_context(servo: DynamixelServo) -> tuple[int, int, int]:
        """(ID, Status Return Level, Return Delay Time): a write that changes them answers as before."""
        return servo.id, servo.get("Status Return Level"), servo.get("Return Delay Time")

    def _addressed(self, ident: int, now: float) -> list[DynamixelServo]:
        """Servos that hear a packet to `ident` (every listening one for broadcast), in ID order."""
        found = [s for s in self.servos if s.listening(now) and (ident == BROADCAST_ID or s.id == ident)]
        found.sort(key=lambda s: s.id)
        for s in found:
            s.heard(now, self.arrived)
        return found

    def _by_id(self, ident: int, now: float) -> DynamixelServo | None:
        """The listening servo with exactly this ID (a block of a SYNC/BULK instruction), if any."""
        for s in self.servos:
            if s.id == ident and s.listening(now):
                s.heard(now, self.arrived)
                return s
        return None
