"""Lynxmotion SSC-32 / SSC-32U driver: the ASCII protocol through pyserial (commands:
docs/hardware.md, "Protocol reference", from the SSC-32U user guide).

Owns: one group move per frame (`#ch P pw ... T period`, so every servo starts and ends the move
together and the move lasts one frame), `S` speed for the gentle neutral approach, `QP` pulse-width
telemetry, and `#chP0` (pulses off) for release. Units are microseconds. The port, the trace and
the non-blocking telemetry are `SerialControllerBus`'s.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

from animatronic.bus.serial_controller import SerialControllerBus


def group_move(goals: Mapping[int, int], time_ms: int | None = None,
               speeds: Mapping[int, int] | None = None) -> bytes:
    """`#0P1500 #1P1600 T10\\r`: all moves in one line start and end together."""
    parts = []
    for ch, pw in sorted(goals.items()):
        part = f"#{ch}P{int(pw)}"
        if speeds and speeds.get(ch):
            part += f"S{int(speeds[ch])}"
        parts.append(part)
    if time_ms:
        parts.append(f"T{int(time_ms)}")
    return (" ".join(parts) + "\r").encode("ascii")


def query_pulse_width(ids: Iterable[int]) -> bytes:
    """`QP0 QP1\\r`: one byte back per channel, the pulse width / 10 us."""
    return ("".join(f"QP{ch} " for ch in ids).rstrip() + "\r").encode("ascii")


class SSC32Bus(SerialControllerBus):
    controller = "SSC-32"
    # QP's byte is pulse / 10 and the board clamps pulses to 500-2500 us: `.` and `+` (a late `Q`
    # reply, 460 and 430 us) are none.
    pulse_range = (500, 2500)

    def __init__(self, port: str, baud: int = 115200, names: Mapping[int, str] | None = None, *,
                 telemetry_hz: float = 5.0, silent_limit: int = 5, reply_timeout_s: float = 0.01,
                 trace_path: str | None = None) -> None:
        super().__init__(port, baud, names, telemetry_hz=telemetry_hz, silent_limit=silent_limit,
                         reply_timeout_s=reply_timeout_s, trace_path=trace_path)
        self._period_ms: int | None = None
        self._speed: dict[int, int] = {}

    def _alive(self) -> bool:
        reply = self._query(b"Q\r", 1)          # Q: moving (+) or done (.)
        if reply is not None and reply not in (b".", b"+"):
            self._desync()                       # a late QP byte: the next try waits for a quiet line
        return reply in (b".", b"+")

    def write_goals(self, goals: Mapping[int, int]) -> None:
        # In a run of frames T = the frame period (the move lasts one frame). A speed S set for
        # the gentle approach to neutral goes with every move, frames too: the board then takes
        # the longer of T and distance / S, so a servo found far from its pose never races there.
        self._send(group_move(goals, self._period_ms, self._speed))
        self._last_goal.update(goals)
        self._record(goals, "goal")

    def _position_query(self, ids: list[int]) -> tuple[bytes, int]:
        return query_pulse_width(ids), len(ids)

    def _positions(self, ids: list[int], reply: bytes) -> dict[int, int]:
        return {ch: 10 * b for ch, b in zip(ids, reply)}

    def set_torque(self, ids: Iterable[int], on: bool) -> None:
        ids = list(ids)
        if on:
            goals = {i: self._last_goal[i] for i in ids if i in self._last_goal}
        else:
            goals = {i: 0 for i in ids}
        if goals:
            # At the set speed: a move without S would restart one in progress at full speed.
            self._send(group_move(goals, None, self._speed if on else None))
            self._record(goals, "goal")

    def set_speed(self, ids: Iterable[int], units_per_s: float | None) -> None:
        for ch in ids:
            self._speed[ch] = int(round(units_per_s)) if units_per_s else 0
        self._record({ch: self._speed[ch] for ch in ids}, "velocity")

    def begin_frames(self, ids: Iterable[int], *, watchdog: bool = True) -> None:
        """From now on every write is one frame: `T` = the frame period."""
        self._period_ms = max(1, round(1000.0 / self._rate_hz))

    def end_frames(self, ids: Iterable[int]) -> None:
        self._period_ms = None

    # ---- telemetry: `QP` for every channel ----------------------------------------------------
    def _telemetry_query(self) -> tuple[bytes, int, object]:
        return (*self._position_query(self._ids), "positions")

    def _decode(self, tag: object, reply: bytes) -> dict[int, int] | None:
        return self._positions(self._ids, reply)
