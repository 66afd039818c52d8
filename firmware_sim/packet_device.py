"""The receive buffer of a simulated bus of addressed servos, and its abandoned-packet rule.

Shared by the Dynamixel (`firmware_sim.dynamixel.packet_bus`) and Feetech (`firmware_sim.feetech.bus`)
device sides, whose framing is each their own (`feed` finds packets in `buffer`): bytes are
appended as they arrive, and a packet that never completes is dropped once the line has been
quiet for the family's `packet_timeout_s`, as the firmware does, so junk never wedges the bus.
"""

from __future__ import annotations

from firmware_sim.wire import Wire


class PacketDevice:
    """Base of a bus's device side: the wire, the bytes of a packet not yet complete, counters."""

    #: How long a quiet line keeps a partial packet (each family's firmware says).
    packet_timeout_s: float

    def __init__(self, wire: Wire) -> None:
        self.wire = wire
        self.buffer = bytearray()
        self.last_rx = 0.0
        self.packets = 0          # well-formed instruction packets handled
        self.rejected = 0         # bad checksums, false headers, abandoned partial packets

    def partial_deadline(self) -> float | None:
        """When a partial packet counts as abandoned (None if nothing is pending)."""
        return self.last_rx + self.packet_timeout_s if self.buffer else None

    def drop_partial(self) -> None:
        """The line stayed quiet past the deadline: forget the partial packet, as the firmware does."""
        if self.buffer:
            self.buffer.clear()
            self.rejected += 1
