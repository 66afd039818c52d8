"""Lynxmotion SSC-32 / SSC-32U firmware: the ASCII command set (SSC-32U user guide). Units: microseconds.

A command line ends with CR (LF and spaces are separators). Understood:
- `#<ch>P<pw>[S<speed>]` ... `[T<ms>]`: a group move. Every channel in the line starts now and
  arrives together, after T ms or after the slowest channel's `distance / S` (us/s), whichever is
  longer. pw is clamped to 500-2500; `P0` stops that channel's pulses. The first move of a channel
  whose pulses are off goes there at once (the board does not know where the servo is).
- `Q` -> `.` when every move is finished, `+` while one is in progress.
- `QP<ch>` (several per line allowed) -> one byte per channel: pulse width / 10.
- `VER` -> the firmware version line.
Channels 0-31. Errors: a line the parser cannot read is ignored as a whole (nothing moves); ESC
(0x1B) cancels the line typed so far; bytes outside printable ASCII are dropped. A line longer
than `MAX_LINE` is discarded.
"""

from __future__ import annotations

import re

from firmware_sim.controller import HobbyController, HobbySim
from firmware_sim.servo import SimContext
from firmware_sim.wire import Wire

CHANNELS = 32
PW_MIN, PW_MAX = 500, 2500
MAX_LINE = 512
VERSION = b"SSC32-V2.50USB\r"
_TOKEN = re.compile(r"#(\d+)|P(\d+)|S(\d+)|T(\d+)|QP(\d+)|(Q)|(VER)", re.IGNORECASE)


class SscChannel:
    """Linear ramps from one pulse width to the next."""

    def __init__(self, ctx: SimContext, start: int) -> None:
        self.ctx = ctx
        self.on = bool(start)
        self.start_pw = self.end_pw = float(start)
        self.t0 = self.t1 = 0.0

    def target(self) -> int:
        return round(self.end_pw) if self.on else 0

    def pulse_at(self, t: float) -> float | None:
        if not self.on:
            return None
        if t >= self.t1 or self.t1 <= self.t0:
            return self.end_pw
        return self.start_pw + (self.end_pw - self.start_pw) * max(0.0, (t - self.t0) / (self.t1 - self.t0))

    def ramping(self, t: float) -> bool:
        return self.on and t < self.t1

    def move(self, pw: int, now: float, duration: float) -> None:
        if pw == 0:
            self.on = False
            return
        if not self.on:
            self.start_pw = self.end_pw = float(pw)
            self.t0 = self.t1 = now
            self.on = True
            return
        self.start_pw = self.pulse_at(now) or float(pw)
        self.end_pw = float(pw)
        self.t0, self.t1 = now, now + duration


class Ssc32Firmware(HobbyController):
    """The SSC-32's serial side: a CR-terminated line parser, 32 channels, group moves and queries."""

    def __init__(self, ctx: SimContext, wire: Wire, starts: dict[int, int]) -> None:
        super().__init__(ctx, wire)
        self.channels = [SscChannel(ctx, starts.get(ch, 0)) for ch in range(CHANNELS)]
        self.line = bytearray()
        self.rejected = 0

    def reset(self) -> None:
        """Power cycle: the board comes up with every output off (it does not know where servos are)."""
        self.line.clear()
        self._replace_channels([SscChannel(self.ctx, 0) for _ in range(CHANNELS)])

    def feed(self, data: bytes, now: float) -> None:
        for byte in data:
            if byte == 0x1B:
                self.line.clear()
            elif byte == 0x0D:
                line, self.line = bytes(self.line), bytearray()
                self.wire.received(len(line) + 1, now)
                self._line(line.decode("ascii", "replace"), now)
            elif 0x20 <= byte < 0x7F or byte in (0x0A, 0x09):
                self.line.append(byte)
                if len(self.line) > MAX_LINE:
                    self.line.clear()
                    self.rejected += 1

    def _line(self, text: str, now: float) -> None:
        compact = re.sub(r"[\s]+", " ", text).strip()
        if not compact:
            return
        moves: dict[int, list[int | None]] = {}     # ch -> [pw, speed]
        order: list[int] = []
        queries: list[tuple[str, int]] = []
        time_ms: int | None = None
        current: int | None = None
        pos = 0
        squeezed = compact.replace(" ", "")
        while pos < len(squeezed):
            m = _TOKEN.match(squeezed, pos)
            if m is None:
                self.rejected += 1
                return                                  # unreadable: the whole line is ignored
            ch, pw, speed, t_ms, qp, q, ver = m.groups()
            if ch is not None:
                current = int(ch)
                if current >= CHANNELS:
                    self.rejected += 1
                    return
                moves.setdefault(current, [None, None])
                order.append(current)
            elif pw is not None or speed is not None:
                if current is None:
                    self.rejected += 1
                    return
                moves[current][0 if pw is not None else 1] = int(pw if pw is not None else speed)
            elif t_ms is not None:
                time_ms = int(t_ms)
            elif qp is not None:
                if int(qp) >= CHANNELS:
                    self.rejected += 1
                    return
                queries.append(("QP", int(qp)))
            elif q is not None:
                queries.append(("Q", 0))
            elif ver is not None:
                queries.append(("VER", 0))
            pos = m.end()
        self.packets += 1
        self._group_move(moves, time_ms, now)
        for kind, ch in queries:
            if kind == "Q":
                moving = any(c.ramping(now) for c in self.channels)
                self.wire.reply(b"+" if moving else b".", now, 0.0)
            elif kind == "QP":
                pw = self.channels[ch].pulse_at(now)
                self.wire.reply(bytes([min(255, round((pw or 0) / 10))]), now, 0.0)
            else:
                self.wire.reply(VERSION, now, 0.0)

    def _group_move(self, moves: dict[int, list[int | None]], time_ms: int | None, now: float) -> None:
        targets: dict[int, tuple[int, int | None]] = {}
        for ch, (pw, speed) in moves.items():
            if pw is None:
                continue            # a speed with no position moves nothing
            targets[ch] = (0 if pw == 0 else max(PW_MIN, min(PW_MAX, pw)), speed)
        if not targets:
            return
        duration = (time_ms or 0) / 1000.0
        for ch, (pw, speed) in targets.items():
            channel = self.channels[ch]
            if pw and speed and channel.on:
                duration = max(duration, abs(pw - (channel.pulse_at(now) or pw)) / speed)
        for ch, (pw, speed) in targets.items():
            servo = self.servos.get(ch)
            if servo is not None:
                servo.advance(now)
            self.channels[ch].move(pw, now, duration)
            if speed is not None:
                self.ctx.trace.record(now, ch, "velocity", speed)
            self.ctx.trace.record(now, ch, "goal" if pw else "torque", pw)
        if time_ms is not None:
            for ch in targets:
                self.ctx.trace.record(now, ch, "time_ms", time_ms)


class Ssc32Sim(HobbySim):
    """The SSC-32 as the `ssc32` family's simulated device (channels start at 1500 us)."""

    units_per_us = 1.0
    home = 1500

    def controller(self, ctx: SimContext, wire: Wire, starts: dict[int, int]) -> Ssc32Firmware:
        return Ssc32Firmware(ctx, wire, starts)
