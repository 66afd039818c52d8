"""Pololu Maestro driver: the compact serial protocol through pyserial (bytes: docs/hardware.md,
"Protocol reference", from Pololu's user's guide).

Owns: Set Target / Set Multiple Targets per frame (quarter-microseconds), Set Speed, Get Position
telemetry, Get Errors health checks, and pulses off (target 0) for release. A Maestro reports the
pulse it is generating, not the horn's angle, and does not know whether a servo is plugged in: its
faults are the controller going silent, reporting errors, or resetting (pulses off). The port,
the trace and the non-blocking telemetry are `SerialControllerBus`'s.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from animatronic.bus.base import BusFault
from animatronic.bus.serial_controller import SerialControllerBus, StreamDesync

SET_TARGET = 0x84
SET_SPEED = 0x87
SET_ACCELERATION = 0x89
SET_MULTIPLE_TARGETS = 0x9F
GET_POSITION = 0x90
GET_ERRORS = 0xA1

ERROR_BITS = {0: "serial signal error", 1: "serial overrun error", 2: "serial buffer full",
              3: "serial CRC error", 4: "serial protocol error", 5: "serial timeout",
              6: "script stack error", 7: "script call stack error", 8: "script program counter error"}
# Script errors do not concern us (we run no script); serial errors mean our commands were garbled.
SERIOUS = 0x1F
#: Bits 9-15 are no error bits: a Get Errors "reply" with any of them set is a late Get Position
#: reply (every pulse from 128 us up has one), not an error report.
DEFINED = 0x01FF


def lo7hi7(value: int) -> bytes:
    value = int(value)
    return bytes((value & 0x7F, (value >> 7) & 0x7F))


def set_target(channel: int, target: int) -> bytes:
    """`84 ch lo7 hi7` (Pololu's guide, docs/hardware.md: 1500 us = 6000 -> `84 02 70 2E` on channel 2)."""
    return bytes((SET_TARGET, channel)) + lo7hi7(target)


def set_multiple_targets(first: int, targets: list[int]) -> bytes:
    return bytes((SET_MULTIPLE_TARGETS, len(targets), first)) + b"".join(lo7hi7(t) for t in targets)


def frame_bytes(goals: Mapping[int, int], multiple: bool) -> bytes:
    """One frame of goals: Set Multiple Targets per run of consecutive channels, else Set Target."""
    if not multiple:
        return b"".join(set_target(ch, v) for ch, v in sorted(goals.items()))
    out = b""
    run: list[int] = []
    first = prev = -2
    for ch, v in sorted(goals.items()):
        if ch != prev + 1 and run:
            out += set_multiple_targets(first, run) if len(run) > 1 else set_target(first, run[0])
            run = []
        if not run:
            first = ch
        run.append(v)
        prev = ch
    if run:
        out += set_multiple_targets(first, run) if len(run) > 1 else set_target(first, run[0])
    return out


class MaestroBus(SerialControllerBus):
    controller = "Maestro"
    # 64 us is the shortest pulse a channel can be set to; 14 bits of quarter-microseconds the longest.
    pulse_range = (256, 16383)

    @classmethod
    def from_config(cls, port: str, bus_config: Any, names: dict[int, str],
                    trace_path: str | None = None) -> "MaestroBus":
        # Set Multiple Targets exists on the Mini Maestro (12/18/24 channels) only; a head that
        # uses a channel above 5 cannot be on a 6-channel Micro Maestro, so it is a Mini.
        multiple = any(ch > 5 for ch in names)
        return cls(port, bus_config.baud, names, multiple_targets=multiple, trace_path=trace_path)

    def __init__(self, port: str, baud: int = 115200, names: Mapping[int, str] | None = None, *,
                 multiple_targets: bool = False, telemetry_hz: float = 10.0, silent_limit: int = 5,
                 reply_timeout_s: float = 0.01, trace_path: str | None = None) -> None:
        self.multiple = bool(multiple_targets)
        super().__init__(port, baud, names, telemetry_hz=telemetry_hz, silent_limit=silent_limit,
                         reply_timeout_s=reply_timeout_s, trace_path=trace_path)

    def _alive(self) -> bool:
        return self._query(bytes((GET_ERRORS,)), 2) is not None

    def write_goals(self, goals: Mapping[int, int]) -> None:
        self._send(frame_bytes(goals, self.multiple))
        self._last_goal.update(goals)
        self._record(goals, "goal")

    def _position_query(self, ids: list[int]) -> tuple[bytes, int]:
        return b"".join(bytes((GET_POSITION, ch)) for ch in ids), 2 * len(ids)

    def _positions(self, ids: list[int], reply: bytes) -> dict[int, int]:
        return {ch: int.from_bytes(reply[2 * k:2 * k + 2], "little") for k, ch in enumerate(ids)}

    def set_torque(self, ids: Iterable[int], on: bool) -> None:
        # A hobby servo holds while it gets pulses; target 0 stops them (the servo goes limp).
        goals = {i: (self._last_goal.get(i, 0) if on else 0) for i in ids}
        goals = {i: v for i, v in goals.items() if v or not on}
        self._send(b"".join(set_target(ch, v) for ch, v in goals.items()))
        self._record(goals, "goal")

    def set_speed(self, ids: Iterable[int], units_per_s: float | None) -> None:
        # Maestro speed unit: 0.25 us per 10 ms = 100 quarter-microseconds per second.
        raw = 0 if not units_per_s else max(1, min(16383, round(units_per_s / 100.0)))
        for ch in ids:
            self._send(bytes((SET_SPEED, ch)) + lo7hi7(raw))
        self._record({ch: raw for ch in ids}, "velocity")

    # ---- telemetry: every 5th query is Get Errors, the others Get Position of every channel ----
    def _telemetry_query(self) -> tuple[bytes, int, object]:
        if self._count % 5 == 0:
            return bytes((GET_ERRORS,)), 2, "errors"
        return (*self._position_query(self._ids), "positions")

    def _decode(self, tag: object, reply: bytes) -> dict[int, int] | None:
        if tag == "errors":
            errors = int.from_bytes(reply, "little")
            if errors & ~DEFINED:
                raise StreamDesync
            if errors & SERIOUS:
                names = ", ".join(n for b, n in ERROR_BITS.items() if errors & (1 << b))
                raise BusFault(f"bus {self.port_name}: Maestro reports {names} "
                               f"(errors 0x{errors:04X})", None, "hardware")
            return None
        return self._positions(self._ids, reply)
