"""Dynamixel bus driver (Protocol 2.0 X-series, Protocol 1.0 AX-series) over `dynamixel-sdk`.

Owns: one sync write of every goal per frame,
present-position telemetry by sync read (the schedule, the silence counting and the held goals are
`packet_bus.PacketBus`'s, shared with any packet protocol), the streaming settings (Return Delay
Time 0, Bus Watchdog armed so a dead host stops the servos), and turning alert bits and Hardware
Error Status into a `BusFault` that names the servo.
Values are device ticks; clamping and calibration happen before values reach this module. The
control-table addresses and error bits are `dynamixel_table`'s, the SDK port's timing `dynamixel_port`'s.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping
from typing import Any

import dynamixel_sdk as sdk

from animatronic.bus.base import BusFault, DriverTrace, open_failure
from animatronic.bus.dynamixel_port import PortHandler, default_latency_ms
from animatronic.bus.dynamixel_table import (ALERT_BIT, AX_SERIES, P1_ERROR_BITS,
                                             WATCHDOG_UNIT_S, X_SERIES, describe_hardware_error)
from animatronic.bus.packet_bus import MAX_TELEMETRY_GAP_S, RETRIES, SILENT_MIN_S
from animatronic.bus.sdk_port import SdkBus
from animatronic.errors import BusError

__all__ = ["DynamixelBus", "MAX_TELEMETRY_GAP_S", "RETRIES", "SILENT_MIN_S"]
COMM_NAMES = {sdk.COMM_RX_TIMEOUT: "no reply", sdk.COMM_RX_CORRUPT: "corrupted reply",
              sdk.COMM_TX_FAIL: "write failed", sdk.COMM_PORT_BUSY: "port busy"}


class DynamixelBus(SdkBus):
    """One Dynamixel bus. `names` maps id -> servo name for messages."""

    sdk_success, sdk_rx_timeout = sdk.COMM_SUCCESS, sdk.COMM_RX_TIMEOUT

    def __init__(self, port: str, baud: int = 1_000_000, protocol: int = 2,
                 names: Mapping[int, str] | None = None, *, latency_ms: float | None = None,
                 telemetry_hz: float | None = None, watchdog_s: float = 0.1,
                 silent_limit: int = 5, trace_path: str | None = None) -> None:
        if protocol not in (1, 2):
            raise BusError(f"bus.protocol: {protocol} is not a Dynamixel protocol (1 or 2)")
        self.protocol = protocol
        self.table = X_SERIES if protocol == 2 else AX_SERIES
        self.telemetry_size = self.table.present_size
        self.port_name = port
        self.baud = int(baud)
        self._port = PortHandler(port)
        self._port.latency_ms = default_latency_ms(port) if latency_ms is None else float(latency_ms)
        self._ph = sdk.PacketHandler(float(protocol))
        try:
            opened = self._port.setBaudRate(self.baud)
        except Exception as e:  # pyserial raises SerialException/OSError; the SDK lets it through
            raise open_failure(port, e) from None
        if not opened:
            raise BusError(f"bus.baud: {baud} is not a baud rate dynamixel-sdk supports")
        self._open = True
        self.trace = DriverTrace(trace_path) if trace_path else None
        # Telemetry: 10 Hz where a sync read takes ~1 ms (1 Mbaud and up), 2 Hz on slow buses.
        if telemetry_hz is None:
            telemetry_hz = 10.0 if self.baud >= 1_000_000 else 2.0
        super().__init__(names, telemetry_hz=telemetry_hz, silent_limit=silent_limit)
        self.watchdog_s = float(watchdog_s)
        self._last_write = 0.0
        self._armed: list[int] = []      # ids whose Bus Watchdog is armed
        self._pending: tuple[list[int], int, object] | None = None   # a sync read in flight
        self._collected: tuple[object, dict[int, tuple[int, int]]] | None = None
        self.counters["watchdog_trips"] = 0
        self._write = sdk.GroupSyncWrite(self._port, self._ph, self.table.goal_position,
                                         self.table.goal_size)

    @classmethod
    def from_config(cls, port: str, bus_config: Any, names: dict[int, str],
                    trace_path: str | None = None) -> "DynamixelBus":
        return cls(port, bus_config.baud, bus_config.protocol or 2, names, trace_path=trace_path)

    # ---- small transactions -------------------------------------------------------------------
    def _check(self, servo_id: int, result: int, error: int, what: str) -> None:
        if result == sdk.COMM_RX_TIMEOUT:
            raise BusFault(f"{self.who(servo_id)}: stopped answering ({what}: no reply)",
                           servo_id, "silent", answering=False)
        if result != sdk.COMM_SUCCESS:
            raise BusFault(f"{self.who(servo_id)}: {what}: {COMM_NAMES.get(result, result)}",
                           servo_id, "silent", answering=False)
        self._check_error_byte(servo_id, error)

    def _check_error_byte(self, servo_id: int, error: int) -> None:
        if self.protocol == 2 and error & ALERT_BIT:
            raise self._hardware_fault(servo_id)
        if self.protocol == 1 and error & sum(1 << b for b in P1_ERROR_BITS):
            raise BusFault(f"{self.who(servo_id)}: {describe_hardware_error(error, P1_ERROR_BITS)}",
                           servo_id, "hardware")

    def _hardware_fault(self, servo_id: int) -> BusFault:
        self._finish_pending()
        for _ in range(RETRIES):
            status, result, _ = self._ph.read1ByteTxRx(self._port, servo_id, self.table.hardware_error)
            if result == sdk.COMM_SUCCESS:
                break
        text = (describe_hardware_error(status) + f" (Hardware Error Status 0x{status:02X})"
                if result == sdk.COMM_SUCCESS else "hardware alert (status unreadable)")
        return BusFault(f"{self.who(servo_id)}: {text}", servo_id, "hardware")

    def _write_item(self, servo_id: int, address: int, size: int, value: int, what: str,
                    command: str | None = None) -> None:
        fn = {1: self._ph.write1ByteTxRx, 2: self._ph.write2ByteTxRx, 4: self._ph.write4ByteTxRx}[size]
        self._finish_pending()
        for _ in range(RETRIES):   # a write is idempotent: repeating it after a lost reply is safe
            result, error = fn(self._port, servo_id, address, int(value) & ((1 << (8 * size)) - 1))
            if result == sdk.COMM_SUCCESS:
                break
        if self.trace and command:
            self.trace.record(servo_id, command, value)
        self._check(servo_id, result, error, what)

    # ---- Bus interface ------------------------------------------------------------------------
    def ping(self, ids: Iterable[int]) -> dict[int, int | None]:
        found: dict[int, int | None] = {}
        self._finish_pending()
        for i in ids:
            found[i] = None
            for _ in range(RETRIES):
                model, result, _ = self._ph.ping(self._port, i)
                if result == sdk.COMM_SUCCESS:
                    found[i] = model
                    break
        return found

    def write_goals(self, goals: Mapping[int, int]) -> None:
        self._finish_pending()
        now = time.monotonic()
        if self._armed and now - self._last_write > 0.8 * self.watchdog_s:
            # A stall longer than the watchdog may have tripped it (goal writes then refused):
            # clearing it and arming it again makes the servos take goals again. A servo that
            # reset meanwhile must be found first: re-arming would hide it from the health read.
            self._check_torque(self._armed)
            self._arm_watchdog(self._armed)
        size = self.table.goal_size
        self._write.clearParam()
        for servo_id, value in goals.items():
            self._write.addParam(servo_id, int(value).to_bytes(size, "little", signed=False))
            if self.trace:
                self.trace.record(servo_id, "goal", value)
        result = self._write.txPacket()
        self._last_write = now
        if result != sdk.COMM_SUCCESS:
            raise BusFault(f"bus {self.port_name}: sync write failed: {COMM_NAMES.get(result, result)}",
                           None, "bus")

    def _read_present(self, ids: list[int]) -> dict[int, int]:
        size = self.table.present_size
        return {i: _signed(value, size)
                for i, (value, _) in self._read_block(ids, self.table.present_position, size).items()}

    def read_position_limits(self, ids: Iterable[int]) -> dict[int, tuple[int, int]] | None:
        """Min/Max Position Limit per id (X series; None on Protocol 1.0), each read tried
        `RETRIES` times: a reply lost on a busy bus must not pass for "nothing to compare"."""
        if self.table.position_limits is None:
            return None
        self._finish_pending()
        out: dict[int, tuple[int, int]] = {}
        for i in ids:
            values = []
            for address in self.table.position_limits:
                for _ in range(RETRIES):
                    value, result, _ = self._ph.read4ByteTxRx(self._port, i, address)
                    if result == sdk.COMM_SUCCESS:
                        values.append(int(value))
                        break
            if len(values) == 2:
                out[i] = (values[0], values[1])
        return out

    def set_torque(self, ids: Iterable[int], on: bool) -> None:
        for i in ids:
            self._write_item(i, self.table.torque_enable, 1, 1 if on else 0, "torque", "torque")

    def set_speed(self, ids: Iterable[int], units_per_s: float | None) -> None:
        raw = 0 if not units_per_s else max(1, round(units_per_s / self.table.units_per_speed_unit))
        for i in ids:
            self._write_item(i, self.table.speed, self.table.speed_size, raw, "speed", "velocity")

    # ---- streaming hooks ----------------------------------------------------------------------
    def prepare_streaming(self, ids: Iterable[int], rate_hz: float) -> None:
        """Return Delay Time 0 on every servo that has another value. It is EEPROM, writable
        only with torque off: a servo already at 0 (every start after the first) keeps its
        torque, so a head holding its pose does not sag while streaming starts."""
        self.start_streaming(ids, rate_hz)
        delays = self._read_block(self.streaming_ids, self.table.return_delay, 1)
        for i, (_, error) in delays.items():
            self._check_error_byte(i, error)
        todo = [i for i in self.streaming_ids if delays.get(i, (None, 0))[0] != 0]
        if not todo:
            return
        self.set_torque(todo, False)    # EEPROM is writable only with torque off
        for i in todo:
            self._write_item(i, self.table.return_delay, 1, 0, "return delay", "return_delay_time")

    def begin_frames(self, ids: Iterable[int], *, watchdog: bool = True) -> None:
        """Arm the Bus Watchdog: from now on a host that stops sending makes the servos stop."""
        if watchdog:
            self._arm_watchdog(list(ids))

    def _arm_watchdog(self, ids: list[int]) -> None:
        if self.table.bus_watchdog is None:
            return
        units = max(1, min(127, round(self.watchdog_s / WATCHDOG_UNIT_S)))
        for i in ids:
            # Writing 0 first clears a tripped watchdog (docs/hardware.md: goals refused until cleared).
            self._write_item(i, self.table.bus_watchdog, 1, 0, "bus watchdog", "bus_watchdog")
            self._write_item(i, self.table.bus_watchdog, 1, units, "bus watchdog", "bus_watchdog")
        self._armed = ids
        self._last_write = time.monotonic()

    def _reset_fault(self, servo_id: int) -> BusFault:
        return BusFault(f"{self.who(servo_id)}: torque switched off by the servo (reset or power loss)",
                        servo_id, "reset")

    def _check_torque(self, ids: list[int]) -> None:
        for i, (value, error) in self._read_block(ids, self.table.torque_enable, 1).items():
            self._check_error_byte(i, error)
            if value == 0:
                raise self._reset_fault(i)

    def _rearm_tripped(self, ids: list[int]) -> None:
        """Servos whose watchdog tripped although this host kept sending (a goal packet that
        reached them late: a USB hiccup, a starved simulator) refuse goals until it is cleared:
        clear and arm it again, and note where each now holds, so that the next goals step from
        there (`held_goals`) instead of jumping from goals the servo never took."""
        self.counters["watchdog_trips"] += len(ids)
        armed = self._armed
        self._arm_watchdog(ids)
        self._armed = armed
        for i, (value, _) in self._read_block(ids, self.table.present_position,
                                              self.table.present_size).items():
            self.hold_at(i, _signed(value, self.table.present_size))

    def end_frames(self, ids: Iterable[int]) -> None:
        """Disarm the watchdog, so a servo holding its pose between runs of frames keeps holding."""
        if self.table.bus_watchdog is None:
            return
        self._armed = []
        for i in ids:
            try:
                self._write_item(i, self.table.bus_watchdog, 1, 0, "bus watchdog", "bus_watchdog")
            except BusFault:
                pass  # a servo that is gone cannot be disarmed; the others still must be

    def read_estimate_s(self, n: int, size: int) -> float:
        """Typical time of one sync read of `n` servos x `size` bytes: bytes on the wire plus one
        latency-timer period (a lost reply costs up to the timeout on top; that is rare)."""
        nbytes = 14 + n + n * (11 + size)
        return nbytes * self._port.tx_time_per_byte / 1000 + self._port.latency_ms / 1000

    def collect_telemetry(self) -> dict[int, int] | None:
        """Protocol 2.0: the sync read requested after frame k's write is collected just before
        frame k+1's, when its replies have long arrived, and checked here."""
        if self._pending is not None:
            self._finish_pending()
        if self._collected is None:
            return None
        (item, size), replies = self._collected
        self._collected = None
        return self._check_replies(replies, item, size)

    def request_telemetry(self) -> dict[int, int] | None:
        """Protocol 2.0: request a sync read (collected before the next write); Protocol 1.0 has
        no sync read: it reads each servo now."""
        item = self._telemetry_item()
        address, size = {"position": (self.table.present_position, self.table.present_size),
                         "torque": (self.table.torque_enable, 1),
                         "watchdog": (self.table.bus_watchdog, 1)}[item]
        if self.protocol == 1:
            self.counters["telemetry_reads"] += 1
            return self._check_replies(self._read_each(self.streaming_ids, address, size), item, size)
        self._request(self.streaming_ids, address, size, (item, size))
        return None

    def _telemetry_item(self) -> str:
        """What this telemetry read asks: present positions, and every 5th read the servos' health.
        While every servo's watchdog is armed, health is the Bus Watchdog itself: armed, it reads
        the value written; tripped, 0xFF (goals refused: the servo froze); after a reset, 0 (RAM
        cleared, so torque is off too). Otherwise health is Torque Enable (0 after a reset)."""
        if self.telemetry_count % 5:
            return "position"
        armed = self.table.bus_watchdog is not None and set(self.streaming_ids) <= set(self._armed)
        return "watchdog" if armed else "torque"

    def _check_replies(self, replies: dict[int, tuple[int, int]], item: str,
                       size: int) -> dict[int, int] | None:
        """Silence, alert bits, torque and watchdog state from one telemetry read; positions if
        it read them."""
        positions: dict[int, int] = {}
        tripped: list[int] = []
        for i in self.streaming_ids:
            if i not in replies:
                self.missed(i)
                continue
            self.answered(i)
            value, error = replies[i]
            self._check_error_byte(i, error)
            if item != "position" and value == 0:
                raise self._reset_fault(i)
            if item == "watchdog" and value == 0xFF:
                tripped.append(i)
            if item == "position":
                positions[i] = _signed(value, size)
        if tripped:
            self._rearm_tripped(tripped)
        if positions and self.trace:
            for i, p in positions.items():
                self.trace.record(i, "present", p)
        return positions or None

    def _request(self, ids: list[int], address: int, size: int, meta: object = None) -> None:
        """Send a sync read; its replies are read by `_receive` (now, or before the next write)."""
        self.counters["telemetry_reads"] += 1
        result = self._ph.syncReadTx(self._port, address, size, list(ids), len(ids), False)
        if result != sdk.COMM_SUCCESS:
            self._port.is_using = False
            raise BusFault(f"bus {self.port_name}: sync read failed: {COMM_NAMES.get(result, result)}",
                           None, "bus")
        self._pending = (list(ids), size, meta)

    def _receive(self) -> dict[int, tuple[int, int]]:
        """The replies to the pending sync read: {id: (value, status error byte)}, whatever their
        order, until the read's timeout (`SdkBus.collect_status`)."""
        assert self._pending is not None
        ids, size, _ = self._pending
        self._pending = None

        def reply(packet: list[int]) -> tuple[int, tuple[int, int]] | None:
            # FF FF FD 00 ID LEN_L LEN_H 55 ERROR PARAMS CRC. Only a status packet with `size`
            # parameters (LEN = size + 4) answers this read: a late reply to an earlier read of
            # another item must not pass for it (a position of 2048 read as torque state 0 is a
            # false "reset").
            if packet[5] | packet[6] << 8 != size + 4:
                return None
            return packet[4], (int.from_bytes(bytes(packet[9:9 + size]), "little"), packet[8])
        return self.collect_status(ids, lambda: self._ph.rxPacket(self._port, False), reply)

    def _finish_pending(self) -> None:
        """Before any other transaction: collect the replies of a telemetry read in flight
        (a write would clear the receive buffer, and on a real bus collide with them)."""
        if self._pending is not None:
            meta = self._pending[2]
            self._collected = (meta, self._receive())

    def _read_block(self, ids: list[int], address: int, size: int) -> dict[int, tuple[int, int]]:
        """Read one item from each id now: {id: (value, status error byte)} for those that replied."""
        self._finish_pending()
        if self.protocol == 1:
            self.counters["telemetry_reads"] += 1
            return self._read_each(ids, address, size)
        self._request(ids, address, size)
        return self._receive()

    def _read_each(self, ids: list[int], address: int, size: int) -> dict[int, tuple[int, int]]:
        got: dict[int, tuple[int, int]] = {}
        for i in ids:
            data, result, error = self._ph.readTxRx(self._port, i, address, size)
            if result == sdk.COMM_SUCCESS:
                got[i] = (int.from_bytes(bytes(data[:size]), "little"), error)
            else:
                self.counters["missing_replies"] += 1
                if result == sdk.COMM_RX_CORRUPT:
                    self.counters["corrupt_replies"] += 1
        return got

def _signed(value: int, size: int) -> int:
    bits = 8 * size
    return value - (1 << bits) if value & (1 << (bits - 1)) else value
