"""Dynamixel Protocol 2.0, device side: framing, CRC-16, byte stuffing, and every instruction.

Written from the ROBOTIS e-manual (Protocol 2.0 page; docs/hardware.md), not from the SDK, so that
it tests the driver. Besides the instructions listed there, FAST_SYNC_READ and FAST_BULK_READ answer
in one chained packet.
Framing: `FF FF FD 00 ID LEN_L LEN_H INST PARAMS CRC_L CRC_H`; the receiver hunts for the header,
waits for LEN bytes, checks the CRC (a unicast packet with a bad CRC gets a CRC error status),
removes stuffing, and dispatches. Bytes that never complete a packet are dropped after
`PACKET_TIMEOUT_S` of silence, so junk on the line never wedges the bus.
"""

from __future__ import annotations

from firmware_sim.dynamixel.packet_bus import BROADCAST_ID, PACKET_TIMEOUT_S, PacketBus
from firmware_sim.dynamixel.servo import DynamixelServo, Err

HEADER = b"\xff\xff\xfd"
MAX_LENGTH = 1024 + 3          # the largest packet a servo's receive buffer takes
__all__ = ["BROADCAST_ID", "PACKET_TIMEOUT_S", "Protocol2Bus", "crc16", "instruction_packet", "status_packet",
           "stuff", "unstuff"]

PING, READ, WRITE, REG_WRITE, ACTION, FACTORY_RESET, REBOOT, CLEAR = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x08, 0x10
STATUS = 0x55
SYNC_READ, SYNC_WRITE, FAST_SYNC_READ, BULK_READ, BULK_WRITE, FAST_BULK_READ = 0x82, 0x83, 0x8A, 0x92, 0x93, 0x9A


def _crc_table() -> list[int]:
    table = []
    for i in range(256):
        crc = i << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x8005) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


_CRC_TABLE = _crc_table()


def crc16(data: bytes) -> int:
    """CRC-16/BUYPASS: polynomial 0x8005, initial value 0, no reflection (the e-manual's)."""
    crc = 0
    for byte in data:
        crc = ((crc << 8) ^ _CRC_TABLE[((crc >> 8) ^ byte) & 0xFF]) & 0xFFFF
    return crc


def stuff(body: bytes) -> bytes:
    """Insert FD after every FF FF FD in `body` (instruction/error and parameters)."""
    out = bytearray()
    for b in body:
        out.append(b)
        if b == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF:
            out.append(0xFD)
    return bytes(out)


def unstuff(body: bytes) -> bytes:
    out = bytearray()
    i = 0
    while i < len(body):
        out.append(body[i])
        if body[i] == 0xFD and len(out) >= 3 and out[-3] == 0xFF and out[-2] == 0xFF \
                and i + 1 < len(body) and body[i + 1] == 0xFD:
            i += 1    # skip the stuffed byte
        i += 1
    return bytes(out)


def _frame(ident: int, body: bytes) -> bytes:
    """Header, ID, length, stuffed body, CRC over everything sent before it."""
    stuffed = stuff(body)
    length = len(stuffed) + 2
    packet = HEADER + bytes([0x00, ident, length & 0xFF, length >> 8]) + stuffed
    crc = crc16(packet)
    return packet + bytes([crc & 0xFF, crc >> 8])


def instruction_packet(ident: int, instruction: int, params: bytes = b"") -> bytes:
    return _frame(ident, bytes([instruction]) + params)


def status_packet(ident: int, error: int, params: bytes = b"") -> bytes:
    return _frame(ident, bytes([STATUS, error]) + params)


class Protocol2Bus(PacketBus):
    """Every servo on one Protocol 2.0 bus, as the bus sees them."""

    # -- receiving ------------------------------------------------------------------------------
    def feed(self, data: bytes, now: float) -> None:
        self.buffer += data
        self.last_rx = now
        while True:
            start = self.buffer.find(HEADER)
            if start < 0:
                # Keep a possible header start (FF or FF FF) for the next read.
                keep = 2 if self.buffer.endswith(b"\xff\xff") else 1 if self.buffer.endswith(b"\xff") else 0
                del self.buffer[:len(self.buffer) - keep]
                return
            del self.buffer[:start]
            if len(self.buffer) < 7:
                return
            length = self.buffer[5] | (self.buffer[6] << 8)
            if self.buffer[3] != 0x00 or length < 3 or length > MAX_LENGTH:
                del self.buffer[:1]       # not a real header: hunt on
                self.rejected += 1
                continue
            total = 7 + length
            if len(self.buffer) < total:
                return
            packet = bytes(self.buffer[:total])
            del self.buffer[:total]
            self._packet(packet, now)

    def _packet(self, packet: bytes, now: float) -> None:
        done = self.wire.received(len(packet), now)
        ident = packet[4]
        crc = packet[-2] | (packet[-1] << 8)
        body_ok = crc16(packet[:-2]) == crc
        if not body_ok:
            self.rejected += 1
            if ident != BROADCAST_ID:
                for servo in self._addressed(ident, now):
                    self._status(servo, Err.CRC, b"", done, level=0)
            return
        body = unstuff(packet[7:-2])
        instruction, params = body[0], body[1:]
        if instruction == STATUS:
            return           # another device's status packet on the shared line
        self.packets += 1
        handler = self._HANDLERS.get(instruction)
        if handler is None:
            if ident != BROADCAST_ID:
                for servo in self._addressed(ident, now):
                    self._status(servo, Err.INSTRUCTION, b"", done, level=0)
            return
        handler(self, ident, params, now, done)

    # -- helpers --------------------------------------------------------------------------------
    def _status(self, servo: DynamixelServo, error: int, params: bytes, ready_at: float, level: int,
                context: tuple[int, int, int] | None = None) -> None:
        """Send a status packet if the servo's Status Return Level allows (`level` = 0 ping, 1 read, 2 all)."""
        ident, return_level, return_delay = context or self._reply_context(servo)
        if level > 0 and return_level < level:
            return
        if servo.alert():
            error |= 0x80
        self.wire.reply(status_packet(ident, error, params), ready_at, return_delay * 2e-6)

    def _trace(self, servo: DynamixelServo, now: float, command: str, value: int = 0) -> None:
        servo.ctx.trace.record(now, servo.spec.id, command, value)

    # -- instructions ---------------------------------------------------------------------------
    def _ping(self, ident: int, params: bytes, now: float, done: float) -> None:
        for servo in self._addressed(ident, now):
            self._trace(servo, now, "ping")
            model = servo.get("Model Number")
            self._status(servo, Err.NONE, bytes([model & 0xFF, model >> 8, servo.get("Firmware Version")]),
                         done, level=0)

    def _read(self, ident: int, params: bytes, now: float, done: float) -> None:
        if ident == BROADCAST_ID:
            return
        for servo in self._addressed(ident, now):
            if len(params) != 4:
                self._status(servo, Err.DATA_LENGTH, b"", done, level=1)
                continue
            address, length = params[0] | params[1] << 8, params[2] | params[3] << 8
            self._trace(servo, now, "read", address)
            err, data = servo.read(address, length, now)
            self._status(servo, err, data, done, level=1)

    def _write_like(self, ident: int, params: bytes, now: float, done: float, register: bool) -> None:
        for servo in self._addressed(ident, now):
            context = self._reply_context(servo)
            if len(params) < 3:
                err = Err.DATA_LENGTH
            else:
                address = params[0] | params[1] << 8
                err, changes = servo.check_write(address, params[2:])
                if err == Err.NONE:
                    if register:
                        servo.registered = (address, bytes(params[2:]))
                        self._trace(servo, now, "reg_write", address)
                    else:
                        servo.apply_write(changes, now)
            if ident != BROADCAST_ID:
                self._status(servo, err, b"", done, level=2, context=context)

    def _write(self, ident: int, params: bytes, now: float, done: float) -> None:
        self._write_like(ident, params, now, done, register=False)

    def _reg_write(self, ident: int, params: bytes, now: float, done: float) -> None:
        self._write_like(ident, params, now, done, register=True)

    def _action(self, ident: int, params: bytes, now: float, done: float) -> None:
        for servo in self._addressed(ident, now):
            err = Err.NONE
            if servo.registered is None:
                err = Err.RESULT_FAIL
            else:
                address, data = servo.registered
                servo.registered = None
                self._trace(servo, now, "action", address)
                err, changes = servo.check_write(address, data)  # the table may have changed since
                if err == Err.NONE:
                    servo.apply_write(changes, now)
            if ident != BROADCAST_ID:
                self._status(servo, err, b"", done, level=2)

    def _factory_reset(self, ident: int, params: bytes, now: float, done: float) -> None:
        if ident == BROADCAST_ID:
            return           # the firmware refuses a broadcast factory reset
        for servo in self._addressed(ident, now):
            option = params[0] if params else 0xFF
            if len(params) != 1 or option not in (0x01, 0x02, 0xFF):
                self._status(servo, Err.DATA_RANGE if params else Err.DATA_LENGTH, b"", done, level=2)
                continue
            if servo.get("Torque Enable"):
                self._status(servo, Err.ACCESS, b"", done, level=2)
                continue
            self._status(servo, Err.NONE, b"", done, level=2)
            self._trace(servo, now, "factory_reset", option)
            servo.factory_reset(option, now)

    def _reboot(self, ident: int, params: bytes, now: float, done: float) -> None:
        for servo in self._addressed(ident, now):
            if ident != BROADCAST_ID:
                self._status(servo, Err.NONE, b"", done, level=2)
            self._trace(servo, now, "reboot")
            servo.reboot(now)

    def _clear(self, ident: int, params: bytes, now: float, done: float) -> None:
        for servo in self._addressed(ident, now):
            ok = params == b"\x01\x44\x58\x4c\x22"
            if ok:
                self._trace(servo, now, "clear", 1)
            if ident != BROADCAST_ID:
                self._status(servo, Err.NONE if ok else Err.DATA_RANGE, b"", done, level=2)

    def _sync_read(self, ident: int, params: bytes, now: float, done: float) -> None:
        if ident != BROADCAST_ID or len(params) < 5:
            return
        address, length = params[0] | params[1] << 8, params[2] | params[3] << 8
        for target in params[4:]:
            servo = self._by_id(target, now)
            if servo is None:
                continue
            self._trace(servo, now, "read", address)
            err, data = servo.read(address, length, now)
            self._status(servo, err, data, done, level=1)

    def _sync_write(self, ident: int, params: bytes, now: float, done: float) -> None:
        if ident != BROADCAST_ID or len(params) < 4:
            return
        address, length = params[0] | params[1] << 8, params[2] | params[3] << 8
        blocks = params[4:]
        if length == 0 or len(blocks) % (1 + length):
            return           # malformed: no servo can tell where its data is
        for i in range(0, len(blocks), 1 + length):
            servo = self._by_id(blocks[i], now)
            if servo is not None:
                err, changes = servo.check_write(address, blocks[i + 1:i + 1 + length])
                if err == Err.NONE:
                    servo.apply_write(changes, now)

    def _bulk_read(self, ident: int, params: bytes, now: float, done: float) -> None:
        if ident != BROADCAST_ID or len(params) % 5:
            return
        for i in range(0, len(params), 5):
            servo = self._by_id(params[i], now)
            if servo is None:
                continue
            address, length = params[i + 1] | params[i + 2] << 8, params[i + 3] | params[i + 4] << 8
            self._trace(servo, now, "read", address)
            err, data = servo.read(address, length, now)
            self._status(servo, err, data, done, level=1)

    def _bulk_write(self, ident: int, params: bytes, now: float, done: float) -> None:
        if ident != BROADCAST_ID:
            return
        i = 0
        while i + 5 <= len(params):
            target, address, length = params[i], params[i + 1] | params[i + 2] << 8, params[i + 3] | params[i + 4] << 8
            data = params[i + 5:i + 5 + length]
            if len(data) < length:
                return
            servo = self._by_id(target, now)
            if servo is not None:
                err, changes = servo.check_write(address, data)
                if err == Err.NONE:
                    servo.apply_write(changes, now)
            i += 5 + length

    def _fast_read(self, requests: list[tuple[DynamixelServo, int, int]], now: float, done: float) -> None:
        """FAST_SYNC_READ / FAST_BULK_READ: one status packet from ID 0xFE carrying, per servo,
        `ERR ID DATA CRC`; each servo's CRC is the running CRC of the packet so far, the last one is
        the packet's. Not byte-stuffed: the SDK reads these packets raw."""
        if not requests:
            return
        blocks = bytearray()
        delay = 0
        for servo, address, length in requests:
            self._trace(servo, now, "read", address)
            err, data = servo.read(address, length, now)
            if len(data) != length:
                data = bytes(length)
            blocks += bytes([err | (0x80 if servo.alert() else 0), servo.id]) + data + b"\0\0"
            delay = max(delay, servo.get("Return Delay Time"))
        length_field = 1 + len(blocks)
        packet = bytearray(HEADER + bytes([0x00, BROADCAST_ID, length_field & 0xFF, length_field >> 8, STATUS]))
        for _, _, data_length in requests:
            packet += blocks[:2 + data_length]
            crc = crc16(packet)
            packet += bytes([crc & 0xFF, crc >> 8])
            blocks = blocks[4 + data_length:]
        self.wire.reply(bytes(packet), done, delay * 2e-6)

    def _fast_sync_read(self, ident: int, params: bytes, now: float, done: float) -> None:
        if ident != BROADCAST_ID or len(params) < 5:
            return
        address, length = params[0] | params[1] << 8, params[2] | params[3] << 8
        found = [(s, address, length) for s in (self._by_id(i, now) for i in params[4:]) if s is not None]
        self._fast_read(found, now, done)

    def _fast_bulk_read(self, ident: int, params: bytes, now: float, done: float) -> None:
        if ident != BROADCAST_ID or len(params) % 5:
            return
        found = []
        for i in range(0, len(params), 5):
            servo = self._by_id(params[i], now)
            if servo is not None:
                found.append((servo, params[i + 1] | params[i + 2] << 8, params[i + 3] | params[i + 4] << 8))
        self._fast_read(found, now, done)

    _HANDLERS = {PING: _ping, READ: _read, WRITE: _write, REG_WRITE: _reg_write, ACTION: _action,
                 FACTORY_RESET: _factory_reset, REBOOT: _reboot, CLEAR: _clear, SYNC_READ: _sync_read,
                 SYNC_WRITE: _sync_write, BULK_READ: _bulk_read, BULK_WRITE: _bulk_write,
                 FAST_SYNC_READ: _fast_sync_read, FAST_BULK_READ: _fast_bulk_read}
