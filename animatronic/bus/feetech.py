"""Feetech bus driver (STS/SMS and SCS series) over `feetech-servo-sdk` (module `scservo_sdk`).

Owns: one SYNC_WRITE of every Goal_Position per frame; present positions at the telemetry rate,
by SYNC_READ on STS (sent after a frame's write, collected before the next one) and on SCS, which
has no SYNC_READ, by reading the servos in turn as the frame's budget allows; the streaming
settings (Return_Delay_Time 0); torque with the EEPROM Lock; Goal_Velocity and Acceleration for the
gentle moves; and turning silence and the status byte's error bits (voltage, angle sensor,
overheat, current, overload) into a `BusFault` that names the servo. The telemetry schedule
within the frame's budget, silence counting and the counters are `packet_bus.PacketBus`'s,
shared with the Dynamixel driver.

The SDK keeps the byte order in a process-wide switch (`PacketHandler(protocol_end)` sets it for
every handler in the process). This driver never reads or sets it: it builds the handler without
the switch, moves bytes only (`readTxRx`, `writeTxRx`, sync writes of byte lists), and encodes
and decodes values itself with its own bus's byte order (`feetech_table`), so an STS and an SCS
bus can be open in one process. Values are device steps; clamping and calibration happen before
values reach this module.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import scservo_sdk as sdk
from scservo_sdk.protocol_packet_handler import protocol_packet_handler

from animatronic.bus import sdk_port
from animatronic.bus.base import BusFault, DriverTrace, open_failure
from animatronic.bus.packet_bus import RETRIES
from animatronic.bus.feetech_table import (ERROR_MASK, SDK_BAUDS, TABLES, describe_error,
                                           from_bytes, to_bytes)
from animatronic.bus.sdk_port import SdkBus, SdkPort
from animatronic.errors import BusError

#: The gentle moves (homing, the way to neutral) ramp up to their speed over this long.
HOMING_RAMP_S = 0.2
COMM_NAMES = {sdk.COMM_RX_TIMEOUT: "no reply", sdk.COMM_RX_CORRUPT: "corrupted reply",
              sdk.COMM_TX_FAIL: "write failed", sdk.COMM_PORT_BUSY: "port busy"}


def default_latency_ms(port: str) -> float:
    """The USB-serial latency timer of `port` (sysfs), 4 ms for a pseudo-terminal, else
    feetech-servo-sdk's 16 ms (see `sdk_port.default_latency_ms`)."""
    return sdk_port.default_latency_ms(port, sdk.port_handler.LATENCY_TIMER)


class PortHandler(SdkPort, sdk.PortHandler):
    """The SDK's port with real receive timeouts, polite polling, and port faults as `BusFault`
    (`sdk_port.SdkPort`'s, shared with the Dynamixel driver's port)."""


class FeetechBus(SdkBus):
    """One Feetech bus of one family (`protocol`: "sts" or "scs"). `names`: id -> servo name.

    The telemetry schedule, silence counting and counters are `PacketBus`'s; this class says how
    Feetech reads: a SYNC_READ in flight between frames (STS), or servos read in turn (SCS)."""

    telemetry_size = 2
    sdk_success, sdk_rx_timeout = sdk.COMM_SUCCESS, sdk.COMM_RX_TIMEOUT

    def __init__(self, port: str, baud: int = 1_000_000, protocol: str = "sts",
                 names: Mapping[int, str] | None = None, *, latency_ms: float | None = None,
                 telemetry_hz: float | None = None, silent_limit: int = 5,
                 trace_path: str | None = None) -> None:
        if protocol not in TABLES:
            raise BusError(f"bus.protocol: {protocol!r} is not a Feetech protocol (sts or scs)")
        if int(baud) not in SDK_BAUDS:
            raise BusError(f"bus.baud: {baud} is not a baud rate feetech-servo-sdk opens "
                           f"({', '.join(map(str, SDK_BAUDS))})")
        self.protocol = protocol
        self.table = TABLES[protocol]
        self.port_name = port
        self.baud = int(baud)
        self._port = PortHandler(port)
        self._port.latency_ms = default_latency_ms(port) if latency_ms is None else float(latency_ms)
        # Not sdk.PacketHandler(end): that sets the process-wide byte order (see the docstring).
        self._ph = protocol_packet_handler()
        try:
            self._port.setBaudRate(self.baud)
        except Exception as e:  # pyserial raises SerialException/OSError; the SDK lets it through
            raise open_failure(port, e) from None
        self._open = True
        self.trace = DriverTrace(trace_path) if trace_path else None
        if telemetry_hz is None:
            # 10 Hz where a read of every servo takes about a millisecond on the wire, 2 Hz below.
            telemetry_hz = 10.0 if self.baud >= 500_000 else 2.0
        super().__init__(names, telemetry_hz=telemetry_hz, silent_limit=silent_limit)
        self._turn = 0                     # SCS: the next servo to read in turn
        self._budget_s = float("inf")      # SCS: this frame's budget, for how many fit
        self._pending: tuple[list[int], str] | None = None    # a SYNC_READ in flight (ids, item)
        self._pending_size = 2
        self._collected: tuple[list[int], str, dict[int, tuple[list[int], int]]] | None = None

    @classmethod
    def from_config(cls, port: str, bus_config: Any, names: dict[int, str],
                    trace_path: str | None = None) -> "FeetechBus":
        return cls(port, bus_config.baud, bus_config.protocol or "sts", names, trace_path=trace_path)

    # ---- small transactions -------------------------------------------------------------------
    def _check_error_byte(self, servo_id: int, error: int) -> None:
        if error & ERROR_MASK:
            raise BusFault(f"{self.who(servo_id)}: {describe_error(error)} (status 0x{error:02X})",
                           servo_id, "hardware")

    def _write(self, servo_id: int, address: int, data: list[int], what: str,
               command: str | None = None, value: int | None = None) -> None:
        self._finish_pending()
        for _ in range(RETRIES):   # a write is idempotent: repeating it after a lost reply is safe
            result, error = self._ph.writeTxRx(self._port, servo_id, address, len(data), data)
            if result == sdk.COMM_SUCCESS:
                break
        if self.trace and command:
            self.trace.record(servo_id, command, data[0] if value is None else value)
        if result != sdk.COMM_SUCCESS:
            raise BusFault(f"{self.who(servo_id)}: stopped answering ({what}: "
                           f"{COMM_NAMES.get(result, result)})", servo_id, "silent", answering=False)
        self._check_error_byte(servo_id, error)

    def _read(self, servo_id: int, address: int, size: int,
              counted: bool = True) -> tuple[list[int], int] | None:
        """One READ: (bytes, status error byte), or None when no good reply came (counted among
        the ridden-out trouble unless `counted` is False: a ping's retries are not telemetry)."""
        data, result, error = self._ph.readTxRx(self._port, servo_id, address, size)
        if result == sdk.COMM_SUCCESS and len(data) == size:
            return list(data), error
        if not counted:
            return None
        self.counters["missing_replies"] += 1
        if result == sdk.COMM_RX_CORRUPT:
            self.counters["corrupt_replies"] += 1
        return None

    # ---- Bus interface ------------------------------------------------------------------------
    def ping(self, ids: Iterable[int]) -> dict[int, int | None]:
        """PING, then the model number (addresses 3-4) in this bus's byte order, per id."""
        found: dict[int, int | None] = {}
        self._finish_pending()
        for i in ids:
            found[i] = None
            for _ in range(RETRIES):
                _, result, _ = self._ph.txRxPacket(self._port, [0xFF, 0xFF, i, 2, sdk.INST_PING, 0])
                if result != sdk.COMM_SUCCESS:
                    continue
                got = self._read(i, self.table.model_number, 2, counted=False)
                if got is not None:
                    found[i] = from_bytes(got[0], self.table, sign_bit=None)
                    break
        return found

    def scan(self, ids: Iterable[int]) -> dict[int, int]:
        """STS: one broadcast PING, which every servo answers in turn (SCS servos do not answer a
        broadcast: each id is pinged once); then the model number of each that answered."""
        wanted = list(ids)
        self._finish_pending()
        found: list[int] = []
        if self.table.has_sync_read:
            result = self._ph.txPacket(self._port, [0xFF, 0xFF, 0xFE, 2, sdk.INST_PING, 0])
            if result == sdk.COMM_SUCCESS:
                self._port.setPacketTimeout(6 * len(wanted))
                while True:
                    packet, result = self._ph.rxPacket(self._port)
                    if result == sdk.COMM_RX_TIMEOUT or (result != sdk.COMM_SUCCESS
                                                         and self._port.isPacketTimeout()):
                        break
                    if result == sdk.COMM_SUCCESS and packet[2] in wanted and packet[2] not in found:
                        found.append(packet[2])
            self._port.is_using = False
        else:
            for i in wanted:
                _, result, _ = self._ph.txRxPacket(self._port, [0xFF, 0xFF, i, 2, sdk.INST_PING, 0])
                if result == sdk.COMM_SUCCESS:
                    found.append(i)
        models = self.ping(sorted(found))
        return {i: m for i, m in models.items() if m is not None}

    def write_goals(self, goals: Mapping[int, int]) -> None:
        self._finish_pending()
        params: list[int] = []
        for servo_id, value in goals.items():
            params += [servo_id] + to_bytes(value, self.table)
            if self.trace:
                self.trace.record(servo_id, "goal", value)
        result = self._ph.syncWriteTxOnly(self._port, self.table.goal_position, 2, params, len(params))
        if result != sdk.COMM_SUCCESS:
            self._port.is_using = False
            raise BusFault(f"bus {self.port_name}: sync write failed: {COMM_NAMES.get(result, result)}",
                           None, "bus")

    def _read_present(self, ids: list[int]) -> dict[int, int]:
        return {i: from_bytes(data, self.table)
                for i, (data, _) in self._read_block(ids, self.table.present_position, 2).items()}

    def set_torque(self, ids: Iterable[int], on: bool) -> None:
        """Torque on holds Goal_Position (the caller has sent it); EEPROM stays locked either way:
        nothing this driver writes is meant to outlive a power cycle."""
        for i in ids:
            self._write(i, self.table.torque_enable, [1 if on else 0], "torque", "torque")
            self._write(i, self.table.lock, [1], "lock", "lock")

    def set_speed(self, ids: Iterable[int], units_per_s: float | None) -> None:
        """Goal_Velocity (0: the servo's own speed) and, for a gentle move, an Acceleration ramp
        (0: none, the shaping stage plans the ramps of the stream itself)."""
        unit = self.table.steps_per_speed_unit
        raw = 0 if not units_per_s else max(1, min(32767, round(units_per_s / unit)))
        acc = 0 if not units_per_s else max(1, min(254, round(units_per_s / HOMING_RAMP_S / 100)))
        for i in ids:
            self._write(i, self.table.goal_velocity, to_bytes(raw, self.table), "speed",
                        "velocity", raw)
            if self.table.acceleration is not None:
                self._write(i, self.table.acceleration, [acc], "acceleration", "acceleration")

    def read_position_limits(self, ids: Iterable[int]) -> dict[int, tuple[int, int]] | None:
        """Min/Max_Position_Limit (addresses 9 and 11, one READ of 4 bytes) per id that answers."""
        self._finish_pending()
        out: dict[int, tuple[int, int]] = {}
        for i in ids:
            for _ in range(RETRIES):
                got = self._read(i, self.table.min_position_limit, 4)
                if got is not None:
                    data = got[0]
                    out[i] = (from_bytes(data[0:2], self.table, None), from_bytes(data[2:4], self.table, None))
                    break
        return out

    # ---- streaming hooks ----------------------------------------------------------------------
    def prepare_streaming(self, ids: Iterable[int], rate_hz: float) -> None:
        """Return_Delay_Time 0 (factory: 500 us per reply). EEPROM on Feetech servos is writable
        with torque on; locked, the change holds until the next power cycle, which is enough."""
        self.start_streaming(ids, rate_hz)
        delays = self._read_block(self.streaming_ids, self.table.return_delay, 1)
        for i in self.streaming_ids:
            if delays.get(i, ([None], 0))[0][0] != 0:     # only where it is not 0 already
                self._write(i, self.table.return_delay, [0], "return delay", "return_delay_time")

    def read_estimate_s(self, n: int, size: int) -> float:
        """Typical time of reading `n` servos x `size` bytes: bytes on the wire plus one latency
        period per transaction (one for a SYNC_READ, one per servo without it)."""
        per_reply = 6 + size
        if self.table.has_sync_read:
            nbytes = 8 + n + n * per_reply
            transactions = 1
        else:
            nbytes = n * (8 + per_reply)
            transactions = n
        return nbytes * self._port.tx_time_per_byte / 1000 + transactions * self._port.latency_ms / 1000

    def telemetry_due(self, frame: int, budget_s: float) -> bool:
        """SCS reads its servos in turn, as many as the frame's budget holds: a read is due when
        one servo's fits (the estimate is linear in the servos, hence the budget times their number)."""
        self._budget_s = budget_s
        if self.table.has_sync_read:
            return super().telemetry_due(frame, budget_s)
        return super().telemetry_due(frame, budget_s * max(1, len(self.streaming_ids)))

    def collect_telemetry(self) -> dict[int, int] | None:
        """STS: the SYNC_READ requested after frame k's write, collected before frame k+1's
        (its replies have long arrived), checked here."""
        self._finish_pending()
        if self._collected is None:
            return None
        asked, item, replies = self._collected
        self._collected = None
        return self._check_replies(replies, item, asked)

    def request_telemetry(self) -> dict[int, int] | None:
        """Present positions, and every fifth read Torque_Enable (0 after a reset or brown-out).
        STS: a SYNC_READ, collected before the next write; SCS: the next servos in turn, now."""
        item = "position" if self.telemetry_count % 5 else "torque"
        address, size = ((self.table.present_position, 2) if item == "position"
                         else (self.table.torque_enable, 1))
        self.counters["telemetry_reads"] += 1
        ids = self.streaming_ids
        if self.table.has_sync_read:
            self._request(ids, address, size, item)
            return None
        one = self.read_estimate_s(1, size)
        fits = len(ids) if self._budget_s == float("inf") else int(self._budget_s / one)
        asked = [ids[(self._turn + k) % len(ids)] for k in range(max(1, min(len(ids), fits)))]
        self._turn += len(asked)
        return self._check_replies(self._read_each(asked, address, size), item, asked)

    def _check_replies(self, replies: dict[int, tuple[list[int], int]], item: str,
                       asked: list[int]) -> dict[int, int] | None:
        """Silence, error bits and torque state from one telemetry read; positions if it read them."""
        positions: dict[int, int] = {}
        for i in asked:
            if i not in replies:
                self.missed(i)
                continue
            self.answered(i)
            data, error = replies[i]
            self._check_error_byte(i, error)
            if item == "torque" and data[0] == 0:
                raise BusFault(f"{self.who(i)}: torque switched off by the servo (reset or power loss)",
                               i, "reset")
            if item == "position":
                positions[i] = from_bytes(data, self.table)
        if positions and self.trace:
            for i, p in positions.items():
                self.trace.record(i, "present", p)
        return positions or None

    def _request(self, ids: list[int], address: int, size: int, item: str = "position") -> None:
        """Send a SYNC_READ; its replies are read by `_receive` (now, or before the next write)."""
        result = self._ph.syncReadTx(self._port, address, size, list(ids), len(ids))
        if result != sdk.COMM_SUCCESS:
            self._port.is_using = False
            raise BusFault(f"bus {self.port_name}: sync read failed: {COMM_NAMES.get(result, result)}",
                           None, "bus")
        self._port.is_using = False
        self._pending = (list(ids), item)
        self._pending_size = size

    def _receive(self) -> dict[int, tuple[list[int], int]]:
        """The replies to the pending SYNC_READ: {id: (bytes, error byte)}, whatever their order,
        until the read's timeout (`SdkBus.collect_status`)."""
        assert self._pending is not None
        ids, _ = self._pending
        size = self._pending_size
        self._pending = None

        def reply(packet: list[int]) -> tuple[int, tuple[list[int], int]] | None:
            # FF FF ID LEN ERROR PARAMS CHECKSUM. Only a status with `size` parameters
            # (LEN = size + 2) answers this read: a late reply to an earlier read of another
            # item must not pass for it.
            if packet[3] != size + 2:
                return None
            return packet[2], (list(packet[5:5 + size]), packet[4])
        return self.collect_status(ids, lambda: self._ph.rxPacket(self._port), reply)

    def _finish_pending(self) -> None:
        """Before any other transaction: collect the replies of a telemetry read in flight."""
        if self._pending is not None:
            asked, item = self._pending
            self._collected = (list(asked), item, self._receive())

    def _read_block(self, ids: list[int], address: int, size: int) -> dict[int, tuple[list[int], int]]:
        self._finish_pending()
        if self.table.has_sync_read:
            self._request(ids, address, size)
            return self._receive()
        return self._read_each(ids, address, size)

    def _read_each(self, ids: list[int], address: int, size: int) -> dict[int, tuple[list[int], int]]:
        got: dict[int, tuple[list[int], int]] = {}
        for i in ids:
            reply = self._read(i, address, size)
            if reply is not None:
                got[i] = reply
        return got
