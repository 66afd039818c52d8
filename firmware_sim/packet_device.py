"""The receive buffer of a simulated bus of addressed servos, and its abandoned-packet rule.

Shared by the Dynamixel (`firmware_sim.dynamixel.packet_bus`) and Feetech (`firmware_sim.feetech.bus`)
device sides (`feed` finds packets in `buffer`; Protocol 1.0 and Feetech share one framing,
`feed_ff_ff`, Protocol 2.0 has its own): bytes are appended as they arrive, and a packet that never completes is dropped once the line has been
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

    def _packet(self, pkt: bytes, now: float) -> None:
        raise NotImplementedError

    def feed_ff_ff(self, data: bytes, now: float, max_length: int = 255) -> None:
        """Packets of the `FF FF ID LENGTH ...` framing (Dynamixel Protocol 1.0, Feetech STS/SCS),
        each handed to `_packet` whole. A run of FF is header padding: the ID is the first byte
        after it that is not FF. A LENGTH below 2 (no instruction and checksum) or above
        `max_length` (more than the receive buffer holds) is a false header, skipped."""
        self.buffer += data
        self.last_rx = now
        while True:
            start = self.buffer.find(b"\xff\xff")
            if start < 0:
                keep = 1 if self.buffer.endswith(b"\xff") else 0
                del self.buffer[:len(self.buffer) - keep]
                return
            del self.buffer[:start]
            while len(self.buffer) > 2 and self.buffer[2] == 0xFF:
                del self.buffer[:1]
            if len(self.buffer) < 4:
                return
            length = self.buffer[3]
            if length < 2 or length > max_length:
                del self.buffer[:2]
                self.rejected += 1
                continue
            total = 4 + length
            if len(self.buffer) < total:
                return
            pkt = bytes(self.buffer[:total])
            del self.buffer[:total]
            self._packet(pkt, now)

    def partial_deadline(self) -> float | None:
        """When a partial packet counts as abandoned (None if nothing is pending)."""
        return self.last_rx + self.packet_timeout_s if self.buffer else None

    def drop_partial(self) -> None:
        """The line stayed quiet past the deadline: forget the partial packet, as the firmware does."""
        if self.buffer:
            self.buffer.clear()
            self.rejected += 1
