"""The Feetech bus, device side: framing, checksum and every instruction (STS/SMS and SCS).

Written from the protocol facts in docs/hardware.md ("Feetech bus servos"), not from an SDK:
- Instruction `FF FF ID LEN INST P1..Pn CHK`, status `FF FF ID LEN ERR P1..Pn CHK`, LEN = n + 2,
  CHK = ~(ID + LEN + INST/ERR + sum(P)) & 0xFF. The broadcast ID is 0xFE.
- PING (0x01), READ (0x02: addr, len), WRITE (0x03: addr, data), REG_WRITE (0x04) + ACTION (0x05),
  SYNC_WRITE (0x83: addr, len, [id, len bytes]...), and on STS/SMS SYNC_READ (0x82: addr, len,
  id...), answered by each listed servo with its own READ-style status, in the order listed.
  SCS firmware does not answer SYNC_READ (Feetech's SCS library has none).
- No reply to a broadcast, except a broadcast PING on STS (every servo answers, in ID order).
  Response_Status_Level 0: only READ and PING are answered; 1: every unicast instruction.
- A bad checksum is ignored (the ERR byte has no checksum bit). The ERR byte carries the servo's
  hardware error bits (voltage, angle sensor, overheat, current, overload).
- A packet that never completes is dropped after `PACKET_TIMEOUT_S` of silence.
"""

from __future__ import annotations

from firmware_sim.feetech.servo import FeetechServo
from firmware_sim.packet_device import PacketDevice
from firmware_sim.wire import Wire

BROADCAST_ID = 0xFE
PACKET_TIMEOUT_S = 0.010
PING, READ, WRITE, REG_WRITE, ACTION, SYNC_READ, SYNC_WRITE = 0x01, 0x02, 0x03, 0x04, 0x05, 0x82, 0x83
MAX_LENGTH = 250


def checksum(body: bytes) -> int:
    return ~sum(body) & 0xFF


def packet(ident: int, first: int, params: bytes = b"") -> bytes:
    """An instruction (first = INST) or status (first = ERR) packet."""
    body = bytes([ident, len(params) + 2, first]) + params
    return b"\xff\xff" + body + bytes([checksum(body)])


class FeetechBus(PacketDevice):
    """Every servo on one Feetech bus, as the bus sees them (one protocol: sts or scs). The receive
    buffer and the abandoned-packet rule are `packet_device.PacketDevice`'s."""

    packet_timeout_s = PACKET_TIMEOUT_S

    def __init__(self, servos: list[FeetechServo], wire: Wire, protocol: str) -> None:
        super().__init__(wire)
        self.servos = servos
        self.protocol = protocol

    # -- receive buffer -------------------------------------------------------------------------
    def feed(self, data: bytes, now: float) -> None:
        self.feed_ff_ff(data, now, MAX_LENGTH)

    # -- dispatch -------------------------------------------------------------------------------
    def _listening(self, now: float) -> list[FeetechServo]:
        found = [s for s in self.servos if s.listening(now)]
        found.sort(key=lambda s: s.id)
        return found

    def _by_id(self, ident: int, now: float) -> FeetechServo | None:
        for s in self.servos:
            if s.id == ident and s.listening(now):
                s.heard(now)
                return s
        return None

    def _status(self, servo: FeetechServo, params: bytes, ready_at: float, always: bool,
                context: tuple[int, int, int] | None = None) -> None:
        """Queue a status packet; `always`: READ and PING, answered whatever the status level."""
        ident, level, delay = context or (servo.id, servo.get("Response_Status_Level"),
                                          servo.get("Return_Delay_Time"))
        if not always and level == 0:
            return
        self.wire.reply(packet(ident, servo.error_bits, params), ready_at, delay * 2e-6)

    def _packet(self, pkt: bytes, now: float) -> None:
        done = self.wire.received(len(pkt), now)
        ident, instruction, params = pkt[2], pkt[4], pkt[5:-1]
        if checksum(pkt[2:-1]) != pkt[-1]:
            self.rejected += 1
            return
        self.packets += 1
        unicast = ident != BROADCAST_ID
        if instruction == SYNC_WRITE:
            self._sync_write(params, now)
            return
        if instruction == SYNC_READ:
            if self.protocol == "sts" and not unicast:
                self._sync_read(params, now, done)
            return
        if unicast:
            servo = self._by_id(ident, now)
            targets = [servo] if servo is not None else []
        else:
            targets = self._listening(now)
            for s in targets:
                s.heard(now)
        for servo in targets:
            self._instruction(servo, instruction, params, unicast, now, done)

    def _instruction(self, servo: FeetechServo, instruction: int, params: bytes, unicast: bool,
                     now: float, done: float) -> None:
        trace = servo.ctx.trace
        if instruction == PING:
            trace.record(now, servo.spec.id, "ping", 0)
            if unicast or self.protocol == "sts":
                self._status(servo, b"", done, always=True)
        elif instruction == READ:
            if unicast and len(params) == 2:
                trace.record(now, servo.spec.id, "read", params[0])
                data = servo.read(params[0], params[1], now)
                if data is not None:
                    self._status(servo, data, done, always=True)
        elif instruction in (WRITE, REG_WRITE):
            context = (servo.id, servo.get("Response_Status_Level"), servo.get("Return_Delay_Time"))
            if len(params) >= 2:
                changes = servo.check_write(params[0], params[1:])
                if changes is not None:
                    if instruction == WRITE:
                        servo.apply_write(changes, now)
                    else:
                        servo.registered = (params[0], bytes(params[1:]))
                        trace.record(now, servo.spec.id, "reg_write", params[0])
            if unicast:
                self._status(servo, b"", done, always=False, context=context)
        elif instruction == ACTION:
            if servo.registered is not None:
                address, data = servo.registered
                servo.registered = None
                changes = servo.check_write(address, data)
                if changes is not None:
                    servo.apply_write(changes, now)
            if unicast:
                self._status(servo, b"", done, always=False)

    def _sync_write(self, params: bytes, now: float) -> None:
        if len(params) < 2:
            return
        address, length = params[0], params[1]
        blocks = params[2:]
        if length == 0 or len(blocks) % (1 + length):
            return
        for i in range(0, len(blocks), 1 + length):
            servo = self._by_id(blocks[i], now)
            if servo is not None:
                changes = servo.check_write(address, blocks[i + 1:i + 1 + length])
                if changes is not None:
                    servo.apply_write(changes, now)

    def _sync_read(self, params: bytes, now: float, done: float) -> None:
        if len(params) < 3:
            return
        address, length = params[0], params[1]
        for ident in params[2:]:
            servo = self._by_id(ident, now)
            if servo is None:
                continue      # a silent servo: the ones after it still answer, in turn
            servo.ctx.trace.record(now, servo.spec.id, "read", address)
            data = servo.read(address, length, now)
            if data is not None:
                self._status(servo, data, done, always=True)
