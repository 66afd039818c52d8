"""Pololu Maestro firmware: the compact, Pololu and Mini SSC serial protocols (Maestro user's guide).

Simulated: a Mini Maestro 24 (channels 0-23, device number 12). Units are quarter-microseconds.
Commands (compact byte; the Pololu protocol sends `AA dev` then the same byte with bit 7 clear):
Set Target `84 ch lo hi` (0 stops the pulses; other targets are clamped to the channel's
min/max, 3968-8000 by default), Set Multiple Targets `9F n first (lo hi)...`, Set Speed `87`
(units of 0.25 us / 10 ms, 0 = unlimited), Set Acceleration `89` (0-255, units of
0.25 us / 10 ms / 80 ms, 0 = unlimited), Get Position `90 ch` (2 bytes, the ramped pulse: hobby
servos report nothing), Get Moving State `93`, Get Errors `A1` (2 bytes, clears them), Go Home `A2`
(each channel's home: its starting position, or pulses off where it started off), Stop Script `A4`.
Mini SSC `FF ch pos`: pos 0-254 maps to 1500 us +/- 476.25 us.

Bad bytes: a data byte where a command byte is due, a command byte interrupting a command, an
unknown command or a channel that does not exist set the Serial Protocol Error bit (0x0010); the
interrupting byte starts the next command, so the parser always resynchronises.
"""

from __future__ import annotations

from firmware_sim.controller import HobbyController, HobbySim
from firmware_sim.physics import Motion
from firmware_sim.servo import SimContext
from firmware_sim.wire import Wire

CHANNELS = 24
DEVICE_NUMBER = 12
DEFAULT_MIN, DEFAULT_MAX = 3968, 8000
ERR_PROTOCOL = 0x0010
SPEED_UNIT = 100.0          # qus/s per speed unit (0.25 us per 10 ms)
ACCEL_UNIT = 1250.0         # qus/s^2 per acceleration unit (speed unit per 80 ms)
UNLIMITED = 1e12
MINI_SSC_RANGE = 1905       # qus each side of neutral for Mini SSC 0..254

SET_TARGET, SET_SPEED, SET_ACCEL, SET_MULTI, GET_POSITION, GET_MOVING, GET_ERRORS, GO_HOME, STOP_SCRIPT = (
    0x84, 0x87, 0x89, 0x9F, 0x90, 0x93, 0xA1, 0xA2, 0xA4)
DATA_BYTES = {SET_TARGET: 3, SET_SPEED: 3, SET_ACCEL: 3, GET_POSITION: 1, GET_MOVING: 0, GET_ERRORS: 0,
              GO_HOME: 0, STOP_SCRIPT: 0}


class MaestroChannel:
    """One output: target, speed, acceleration, and the ramped pulse."""

    def __init__(self, ctx: SimContext, home: int) -> None:
        self.ctx = ctx
        self.home = home
        self.pulse = Motion(home or 6000, v_max=UNLIMITED, a_max=UNLIMITED, deadband=0.0)
        self.min, self.max = DEFAULT_MIN, DEFAULT_MAX
        self.speed = 0
        self.accel = 0
        self._target = 0
        self.set_target(home, ctx.now(), record=False)

    def target(self) -> int:
        return self._target

    def set_target(self, value: int, now: float, record: bool = True, servo: int | None = None) -> None:
        self.pulse.advance(now)
        if value != 0:
            value = max(self.min, min(self.max, value))
        if value and (not self._target or (self.speed == 0 and self.accel == 0)):
            # Pulses restart at the new target; with no speed or acceleration limit the pulse jumps.
            self.pulse.position = float(value)
            self.pulse.velocity = 0.0
        self._target = value
        self.pulse.drive(float(value) if value else None)
        if record and servo is not None:
            self.ctx.trace.record(now, servo, "goal" if value else "torque", value)

    def set_speed(self, value: int, now: float) -> None:
        self.pulse.advance(now)
        self.speed = value
        self.pulse.v_max = value * SPEED_UNIT if value else UNLIMITED

    def set_accel(self, value: int, now: float) -> None:
        self.pulse.advance(now)
        self.accel = min(value, 255)
        self.pulse.a_max = self.accel * ACCEL_UNIT if self.accel else UNLIMITED

    def pulse_at(self, t: float) -> float | None:
        if not self._target:
            return None
        self.pulse.advance(t)
        return self.pulse.position

    def ramping(self, t: float) -> bool:
        self.pulse.advance(t)
        return bool(self._target) and self.pulse.moving

    def position(self, t: float) -> int:
        p = self.pulse_at(t)
        return 0 if p is None else round(p)


class MaestroFirmware(HobbyController):
    """The Maestro's serial side: a byte parser for the three protocols, 24 channels, the error register."""

    def __init__(self, ctx: SimContext, wire: Wire, homes: dict[int, int]) -> None:
        super().__init__(ctx, wire)
        self.homes = homes
        self.channels = [MaestroChannel(ctx, homes.get(ch, 0)) for ch in range(CHANNELS)]
        self.errors = 0
        self.pending = bytearray()      # the command being received

    def reset(self) -> None:
        """Power cycle: every channel back to its start-up state, errors cleared."""
        self.errors = 0
        self.pending.clear()
        self._replace_channels([MaestroChannel(self.ctx, self.homes.get(ch, 0)) for ch in range(CHANNELS)])

    # -- parsing --------------------------------------------------------------------------------
    def feed(self, data: bytes, now: float) -> None:
        for byte in data:
            self._byte(byte, now)

    def _byte(self, byte: int, now: float) -> None:
        if self.pending and self.pending[0] == 0xFF:       # Mini SSC: full 8-bit data bytes
            self.pending.append(byte)
            if len(self.pending) == 3:
                self._mini_ssc(self.pending[1], self.pending[2], now)
                self.pending.clear()
            return
        if byte & 0x80:
            if self.pending:
                self.errors |= ERR_PROTOCOL                # a command interrupted by another
            self.pending = bytearray([byte])
            if byte == 0xAA or byte == 0xFF:
                return
            self._check_complete(now)
            return
        if not self.pending:
            self.errors |= ERR_PROTOCOL                    # a data byte with no command
            return
        self.pending.append(byte)
        self._check_complete(now)

    def _check_complete(self, now: float) -> None:
        p = self.pending
        if p[0] == 0xAA:
            if len(p) < 3:
                return
            cmd, body, addressed = p[2] | 0x80, p[3:], p[1] == DEVICE_NUMBER
        else:
            cmd, body, addressed = p[0], p[1:], True
        if cmd == SET_MULTI:
            if len(body) < 2 or len(body) < 2 + 2 * body[0]:
                return
        elif cmd in DATA_BYTES:
            if len(body) < DATA_BYTES[cmd]:
                return
        else:
            self.errors |= ERR_PROTOCOL
            self.pending.clear()
            return
        self.pending.clear()
        self.wire.received(len(p), now)
        if addressed:
            self.packets += 1
            self._command(cmd, bytes(body), now)

    # -- commands -------------------------------------------------------------------------------
    def _channel(self, ch: int) -> MaestroChannel | None:
        if ch >= CHANNELS:
            self.errors |= ERR_PROTOCOL
            return None
        return self.channels[ch]

    def _sync(self, ch: int, now: float) -> None:
        servo = self.servos.get(ch)
        if servo is not None:
            servo.advance(now)

    def _command(self, cmd: int, body: bytes, now: float) -> None:
        trace = self.ctx.trace
        if cmd in (SET_TARGET, SET_SPEED, SET_ACCEL):
            channel = self._channel(body[0])
            if channel is None:
                return
            value = body[1] | (body[2] << 7)
            self._sync(body[0], now)
            if cmd == SET_TARGET:
                channel.set_target(value, now, servo=body[0])
            elif cmd == SET_SPEED:
                channel.set_speed(value, now)
                trace.record(now, body[0], "velocity", value)
            else:
                channel.set_accel(value, now)
                trace.record(now, body[0], "acceleration", value)
        elif cmd == SET_MULTI:
            count, first = body[0], body[1]
            if first + count > CHANNELS:
                self.errors |= ERR_PROTOCOL
                return
            for i in range(count):
                self._sync(first + i, now)
                self.channels[first + i].set_target(body[2 + 2 * i] | (body[3 + 2 * i] << 7), now, servo=first + i)
        elif cmd == GET_POSITION:
            channel = self._channel(body[0])
            if channel is not None:
                position = channel.position(now)
                self._reply(bytes([position & 0xFF, position >> 8]), now)
        elif cmd == GET_MOVING:
            moving = any(c.ramping(now) for c in self.channels)
            self._reply(bytes([int(moving)]), now)
        elif cmd == GET_ERRORS:
            errors, self.errors = self.errors, 0
            self._reply(bytes([errors & 0xFF, errors >> 8]), now)
        elif cmd == GO_HOME:
            for ch, channel in enumerate(self.channels):
                self._sync(ch, now)
                channel.set_target(channel.home, now, servo=ch if ch in self.servos else None)
        # STOP_SCRIPT: no script runs in the simulator; accepted and ignored.

    def _mini_ssc(self, ch: int, position: int, now: float) -> None:
        self.wire.received(3, now)
        if ch >= CHANNELS or position > 254:
            self.errors |= ERR_PROTOCOL
            return
        self._sync(ch, now)
        self.channels[ch].set_target(6000 + round((position - 127) * MINI_SSC_RANGE / 127), now, servo=ch)

    def _reply(self, data: bytes, now: float) -> None:
        self.wire.reply(data, now, 0.0)


class MaestroSim(HobbySim):
    """The Maestro as the `maestro` family's simulated device (channels start at 1500 us)."""

    units_per_us = 4.0
    home = 6000

    def controller(self, ctx: SimContext, wire: Wire, starts: dict[int, int]) -> MaestroFirmware:
        return MaestroFirmware(ctx, wire, starts)
