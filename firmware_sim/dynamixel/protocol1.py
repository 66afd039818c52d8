"""Dynamixel Protocol 1.0, device side (AX-12A and other older servos).

`FF FF ID LEN INST PARAMS CHK`, LEN = len(PARAMS) + 2, CHK = ~(ID + LEN + INST + sum(PARAMS)).
Status: `FF FF ID LEN ERR PARAMS CHK`. The error byte is a bit field (e-manual, Protocol 1.0):
bit 0 input voltage, 1 angle limit, 2 overheating, 3 range, 4 checksum, 5 overload, 6 instruction.
Instructions: PING, READ, WRITE, REG_WRITE, ACTION, RESET (factory reset), SYNC_WRITE. A packet
that never completes is dropped after `PACKET_TIMEOUT_S` of silence.
"""

from __future__ import annotations

from firmware_sim.dynamixel.packet_bus import BROADCAST_ID, PACKET_TIMEOUT_S, PacketBus
from firmware_sim.dynamixel.servo import DynamixelServo, Err

__all__ = ["BROADCAST_ID", "PACKET_TIMEOUT_S", "Protocol1Bus", "checksum", "packet"]
PING, READ, WRITE, REG_WRITE, ACTION, RESET, SYNC_WRITE = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x83

ERR_VOLTAGE, ERR_ANGLE, ERR_OVERHEAT, ERR_RANGE, ERR_CHECKSUM, ERR_OVERLOAD, ERR_INSTRUCTION = (
    0x01, 0x02, 0x04, 0x08, 0x10, 0x20, 0x40)


def checksum(body: bytes) -> int:
    return ~sum(body) & 0xFF


def packet(ident: int, first: int, params: bytes = b"") -> bytes:
    """An instruction (first = INST) or status (first = ERR) packet."""
    body = bytes([ident, len(params) + 2, first]) + params
    return b"\xff\xff" + body + bytes([checksum(body)])


def _p1_error(servo: DynamixelServo, err: Err, goal_value: int | None = None) -> int:
    """Map the firmware's verdict onto Protocol 1.0 error bits."""
    bits = servo.p1_error_bits
    if err == Err.DATA_RANGE and goal_value is not None:
        bits |= ERR_ANGLE
    elif err in (Err.DATA_RANGE, Err.DATA_LENGTH, Err.ACCESS, Err.RESULT_FAIL):
        bits |= ERR_RANGE
    elif err == Err.INSTRUCTION:
        bits |= ERR_INSTRUCTION
    elif err == Err.CRC:
        bits |= ERR_CHECKSUM
    return bits


class Protocol1Bus(PacketBus):
    """Every servo on one Protocol 1.0 bus, as the bus sees them."""

    def feed(self, data: bytes, now: float) -> None:
        self.feed_ff_ff(data, now)

    def _status(self, servo: DynamixelServo, error: int, params: bytes, ready_at: float, level: int,
                context: tuple[int, int, int] | None = None) -> None:
        ident, return_level, return_delay = context or self._reply_context(servo)
        if level > 0 and return_level < level:
            return
        self.wire.reply(packet(ident, error, params), ready_at, return_delay * 2e-6)

    def _packet(self, pkt: bytes, now: float) -> None:
        done = self.wire.received(len(pkt), now)
        ident, instruction, params = pkt[2], pkt[4], pkt[5:-1]
        unicast = ident != BROADCAST_ID
        if checksum(pkt[2:-1]) != pkt[-1]:
            self.rejected += 1
            if unicast:
                for servo in self._addressed(ident, now):
                    self._status(servo, ERR_CHECKSUM | servo.p1_error_bits, b"", done, level=0)
            return
        self.packets += 1
        if instruction == SYNC_WRITE:
            self._sync_write(params, now)
            return
        for servo in self._addressed(ident, now):
            trace = servo.ctx.trace
            if instruction == PING:
                trace.record(now, servo.spec.id, "ping", 0)
                if unicast:
                    self._status(servo, servo.p1_error_bits, b"", done, level=0)
            elif instruction == READ:
                if not unicast:
                    continue
                if len(params) != 2:
                    self._status(servo, _p1_error(servo, Err.DATA_LENGTH), b"", done, level=1)
                    continue
                trace.record(now, servo.spec.id, "read", params[0])
                err, data = servo.read(params[0], params[1], now)
                self._status(servo, _p1_error(servo, err), data, done, level=1)
            elif instruction in (WRITE, REG_WRITE):
                context = self._reply_context(servo)
                err, goal = Err.DATA_LENGTH, None
                if len(params) >= 2:
                    err, changes = servo.check_write(params[0], params[1:])
                    goal = params[0] if params[0] == servo.items["Goal Position"].address else None
                    if err == Err.NONE:
                        if instruction == WRITE:
                            servo.apply_write(changes, now)
                        else:
                            servo.registered = (params[0], bytes(params[1:]))
                            trace.record(now, servo.spec.id, "reg_write", params[0])
                if unicast:
                    self._status(servo, _p1_error(servo, err, goal), b"", done, level=2, context=context)
            elif instruction == ACTION:
                if servo.registered is not None:
                    address, data = servo.registered
                    servo.registered = None
                    err, changes = servo.check_write(address, data)
                    if err == Err.NONE:
                        servo.apply_write(changes, now)
            elif instruction == RESET:
                if unicast:
                    self._status(servo, 0, b"", done, level=2)
                trace.record(now, servo.spec.id, "factory_reset", 0xFF)
                servo.factory_reset(0xFF, now)
            elif unicast:
                self._status(servo, ERR_INSTRUCTION | servo.p1_error_bits, b"", done, level=0)

    def _sync_write(self, params: bytes, now: float) -> None:
        if len(params) < 2:
            return
        address, length = params[0], params[1]
        blocks = params[2:]
        if length == 0 or len(blocks) % (1 + length):
            return
        for i in range(0, len(blocks), 1 + length):
            servo = self._by_id(blocks[i], now)    # a block names one servo, never the broadcast ID
            if servo is not None:
                err, changes = servo.check_write(address, blocks[i + 1:i + 1 + length])
                if err == Err.NONE:
                    servo.apply_write(changes, now)
