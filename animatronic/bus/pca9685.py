"""PCA9685 16-channel PWM board driver (Adafruit servo HAT / Bonnet, Waveshare HAT, bare boards).

Owns: the frequency set-up, one frame of pulses per I2C transaction, full OFF for "torque off",
reading back the pulses the board generates, and noticing a board that restarted or vanished.
Servo ids are the board's channels 0-15; device units are microseconds of pulse.

The driver talks to an SMBus-shaped transport, the narrow seam that lets the very same code run
on hardware and on the simulator: `smbus2.SMBus(n)` on `/dev/i2c-N` (the kernel's i2c-dev), or
for `port: sim` the simulator's register-level board (`firmware_sim.pca9685_bus.SimI2CBus`, which
the command layer passes in: this package never imports the simulator). It uses three calls of
that transport: `read_byte_data`, `write_byte_data` and `i2c_rdwr` (`write_i2c_block_data` stops
at 32 bytes, eight channels).

Register facts (docs/hardware.md#pca9685 has the wiring):
- frequency: PRE_SCALE = round(f_osc / (4096 f)) - 1 (121 at 50 Hz with the nominal 25 MHz; a
  board whose oscillator is off nominal gets `oscillator_hz`). PRE_SCALE is only taken while
  MODE1.SLEEP is set, so: sleep (RESTART masked), PRE_SCALE, MODE2 = OUTDRV, wake with
  auto-increment, wait 500 µs for the oscillator, then RESTART. A board found already running at
  the right prescale with auto-increment on is left alone (it keeps holding its pose);
- a frame: one combined transaction, one message per run of consecutive channels starting at
  LEDn_ON_L = 0x06 + 4n, four bytes per channel (ON = 0, OFF = pulse in ticks, 12 bits). With
  MODE2.OCH = 0 the outputs change at the transaction's STOP: every channel of a frame together;
- torque off: the full-OFF bit (bit 4 of LEDn_OFF_H); full OFF is also the power-on state;
- feedback: none from the servos. The LED registers read back say which pulse the board is
  generating (0: none), like a Maestro's Get Position; MODE1 read back says whether the board has
  restarted since (power-on state: SLEEP set, auto-increment clear): a brown-out is a `BusFault`
  ("reset"), and a transfer nobody acknowledges, after `TRIES` tries, a `BusFault` naming the bus.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping
from typing import Any, Protocol

import animatronic.families.pca9685 as family
from animatronic.bus.base import BusFault, DriverTrace, StreamingBus, port_error, port_gone
from animatronic.errors import BusError, ConfigError

MODE1, MODE2, LED0_ON_L, PRE_SCALE = 0x00, 0x01, 0x06, 0xFE
RESTART, AI, SLEEP = 0x80, 0x20, 0x10
OUTDRV = 0x04
FULL = 0x10
CHANNELS = 16
COUNTS = family.COUNTS
NOMINAL_OSC_HZ = family.NOMINAL_OSC_HZ
#: The oscillator needs 500 µs after SLEEP is cleared before RESTART may be written.
WAKE_S = 0.0006
#: Tries of a transfer before the board counts as gone (noise on a long bus fails one now and then).
TRIES = 3
DEFAULT_ADDRESS = 0x40


class I2CTransport(Protocol):
    """What the driver needs of `smbus2.SMBus`."""

    def read_byte_data(self, i2c_addr: int, register: int) -> int: ...
    def write_byte_data(self, i2c_addr: int, register: int, value: int) -> None: ...
    def i2c_rdwr(self, *msgs) -> None: ...
    def close(self) -> None: ...


def prescale_for(pwm_hz: float, oscillator_hz: float = NOMINAL_OSC_HZ) -> int:
    """PRE_SCALE for `pwm_hz` (families.pca9685.prescale); ConfigError when the board cannot."""
    value = family.prescale(pwm_hz, oscillator_hz)
    if value is None:
        raise ConfigError(f"bus.pwm_hz: {family.pwm_range_message(pwm_hz, oscillator_hz)}")
    return value


def frame_messages(address: int, counts: Mapping[int, tuple[int, int]]):
    """The `i2c_msg` writes of one frame: one per run of consecutive channels, each starting at the
    run's LEDn_ON_L, with (ON_L, ON_H, OFF_L, OFF_H) per channel from `counts[ch] = (on, off)`
    (13-bit values: bit 12 is the full ON / full OFF bit)."""
    from smbus2 import i2c_msg

    msgs = []
    run: list[int] = []
    for ch in sorted(counts):
        if run and ch != run[-1] + 1:
            msgs.append(_run_message(i2c_msg, address, run, counts))
            run = []
        run.append(ch)
    if run:
        msgs.append(_run_message(i2c_msg, address, run, counts))
    return msgs


def _run_message(i2c_msg, address: int, run: list[int], counts: Mapping[int, tuple[int, int]]):
    data = [LED0_ON_L + 4 * run[0]]
    for ch in run:
        on, off = counts[ch]
        data += [on & 0xFF, on >> 8, off & 0xFF, off >> 8]
    return i2c_msg.write(address, data)


def device_path(port: str, i2c_bus: int) -> str:
    """The i2c-dev node a hardware port means: `i2c` is `/dev/i2c-<i2c_bus>`; anything else is a path."""
    return f"/dev/i2c-{int(i2c_bus)}" if port == "i2c" else port


def open_i2c(path: str, key: str = "bus.i2c_bus") -> I2CTransport:
    """`smbus2.SMBus` on `path`; what goes wrong opening it is a BusError naming `key` (the robot
    file's key the path came from) and saying what to do."""
    import glob

    from smbus2 import SMBus
    try:
        return SMBus(path)
    except FileNotFoundError:
        found = sorted(glob.glob("/dev/i2c-*"))
        raise BusError(f"{key}: {path} does not exist: enable I2C (Raspberry Pi: "
                       f"`sudo raspi-config nonint do_i2c 0`, or dtparam=i2c_arm=on in config.txt, "
                       f"then reboot; elsewhere `sudo modprobe i2c-dev`); I2C buses here: "
                       f"{', '.join(found) or 'none'}") from None
    except PermissionError:
        raise BusError(f"{key}: cannot open {path}: permission denied: add your user to the "
                       f"i2c group (`sudo adduser $USER i2c`) and log in again") from None
    except OSError as e:
        raise BusError(f"{key}: cannot open {path}: {port_error(e)} (not an I2C bus?)") from None


class Pca9685Bus(StreamingBus):
    """One PCA9685 at `address` on an SMBus-shaped `transport`."""

    has_feedback = True       # the pulse the board generates, read back (not the horn's angle)
    can_release = True
    zero_is_unknown = True    # 0 = no pulses (power-up): the servo is wherever it was left
    ramps_on_device = False   # no speed limit on the board: a new pulse is a step
    controller = "PCA9685"

    @classmethod
    def from_config(cls, port: str, bus_config: Any, names: dict[int, str],
                    trace_path: str | None = None) -> "Pca9685Bus":
        """The board a robot file's `bus:` names (`bus.options`: i2c_bus, address, pwm_hz,
        oscillator_hz), on smbus2's /dev/i2c-N."""
        path = device_path(port, bus_config.options["i2c_bus"])
        transport = open_i2c(path, "bus.i2c_bus" if port == "i2c" else "bus.port")
        return cls.on_transport(transport, bus_config, names, path, trace_path)

    @classmethod
    def on_transport(cls, transport: I2CTransport, bus_config: Any, names: Mapping[int, str],
                     port_name: str, trace_path: str | None = None) -> "Pca9685Bus":
        """The board on an SMBus-shaped `transport` (smbus2's, or the simulator's); the transport
        is closed if the driver cannot be made (a pwm_hz the oscillator cannot give)."""
        o = bus_config.options
        try:
            return cls(transport, address=o["address"], pwm_hz=o["pwm_hz"], oscillator_hz=o["oscillator_hz"],
                       names=names, port_name=port_name, trace_path=trace_path)
        except BaseException:
            transport.close()
            raise

    def __init__(self, transport: I2CTransport, *, address: int = DEFAULT_ADDRESS, pwm_hz: float = 50.0,
                 oscillator_hz: float = NOMINAL_OSC_HZ, names: Mapping[int, str] | None = None,
                 port_name: str = "/dev/i2c-1", trace_path: str | None = None,
                 telemetry_hz: float = 10.0) -> None:
        self.names = dict(names or {})
        self.address = int(address)
        self.pwm_hz = float(pwm_hz)
        self.oscillator_hz = float(oscillator_hz)
        self.prescale = prescale_for(self.pwm_hz, self.oscillator_hz)
        #: one count of the 4096 in a period, in µs (4.88 µs at 50 Hz)
        self.tick_us = (self.prescale + 1) * 1e6 / self.oscillator_hz
        self.port_name = f"{port_name} (PCA9685 at 0x{self.address:02X})"
        self.telemetry_hz = float(telemetry_hz)
        self.trace = DriverTrace(trace_path) if trace_path else None
        self._bus: I2CTransport | None = transport
        self._ids: list[int] = []
        self._count_range: dict[int, tuple[int, int]] = {}
        self._rate_hz = 100.0
        self._last_goal: dict[int, int] = {}
        self._configured = False
        self.counters = {"retried_transfers": 0, "telemetry_reads": 0}
        try:
            self._configure()
        except BusFault:
            pass           # not there (yet): ping says so, the first write tries again

    # ---- transfers ------------------------------------------------------------------------
    def _do(self, fn, *args):
        """One transfer, tried up to TRIES times; a board that never acknowledges is a BusFault."""
        if self._bus is None:
            raise BusFault(f"bus {self.port_name}: closed", None, "bus", answering=False)
        for attempt in range(TRIES):
            try:
                return fn(*args)
            except OSError as e:
                if attempt == TRIES - 1:
                    raise port_gone(self.port_name, e) from None
                self.counters["retried_transfers"] += 1

    def _read(self, register: int) -> int:
        return self._do(self._bus.read_byte_data, self.address, register)   # type: ignore[union-attr]

    def _write(self, register: int, value: int) -> None:
        self._do(self._bus.write_byte_data, self.address, register, value)  # type: ignore[union-attr]

    def _rdwr(self, *msgs) -> None:
        self._do(self._bus.i2c_rdwr, *msgs)                                # type: ignore[union-attr]

    # ---- set-up -----------------------------------------------------------------------------
    def _running_as_configured(self, mode1: int) -> bool:
        return not mode1 & (SLEEP | RESTART) and bool(mode1 & AI)

    def _configure(self) -> None:
        """The datasheet's frequency sequence; skipped where the board already runs at it."""
        mode1 = self._read(MODE1)
        if self._running_as_configured(mode1) and self._read(PRE_SCALE) == self.prescale:
            self._configured = True
            return
        self._write(MODE1, (mode1 & ~RESTART & 0xFF) | SLEEP)    # oscillator off: PRE_SCALE is taken
        self._write(PRE_SCALE, self.prescale)
        self._write(MODE2, OUTDRV)                                # totem pole; outputs change on STOP
        awake = (mode1 & ~(RESTART | SLEEP) & 0xFF) | AI
        self._write(MODE1, awake)
        time.sleep(WAKE_S)                                        # the oscillator settles
        self._write(MODE1, awake | RESTART)                       # outputs that ran before, again
        self._configured = True

    def _ensure_configured(self) -> None:
        if not self._configured:
            self._configure()

    # ---- units ------------------------------------------------------------------------------
    def keep_within(self, limits: Mapping[int, tuple[int, int]]) -> None:
        # The nearest count to a goal at a limit can lie up to half a count (2.4 µs at 50 Hz)
        # beyond it (1950 µs -> 400 counts = 1952 µs): the counts a channel may take are those
        # whose pulse is inside its limits.
        self._count_range = {ch: (math.ceil(lo / self.tick_us - 1e-9), math.floor(hi / self.tick_us + 1e-9))
                             for ch, (lo, hi) in limits.items()}

    def counts(self, pulse_us: int, channel: int | None = None) -> int:
        """OFF count for a pulse (ON = 0): at least 1, at most 4095 (a whole period is full ON);
        on a channel with limits (`keep_within`), a count whose pulse is inside them."""
        count = round(pulse_us / self.tick_us)
        lo, hi = self._count_range.get(channel, (1, COUNTS - 1))
        if lo <= hi:                  # limits narrower than one count: the nearest, as before
            count = max(lo, min(hi, count))
        return max(1, min(COUNTS - 1, count))

    def _pulse_us(self, on_l: int, on_h: int, off_l: int, off_h: int) -> int:
        if off_h & FULL or on_h & FULL:
            return 0
        ticks = (((off_h & 0x0F) << 8 | off_l) - ((on_h & 0x0F) << 8 | on_l)) % COUNTS
        return round(ticks * self.tick_us)

    def _record(self, values: Mapping[int, int], command: str) -> None:
        if self.trace:
            for ch, v in values.items():
                self.trace.record(ch, command, v)

    # ---- Bus interface ----------------------------------------------------------------------
    def close(self) -> None:
        try:
            if self._bus is not None:
                bus, self._bus = self._bus, None
                try:
                    bus.close()
                finally:
                    if self.trace:
                        self.trace.close()
        finally:
            self.run_closers()

    def ping(self, ids: Iterable[int]) -> dict[int, int | None]:
        """0 for every channel while the board acknowledges (it has no model number), else None."""
        ids = list(ids)
        try:
            self._read(MODE1)
        except BusFault:
            return {i: None for i in ids}
        return {i: 0 for i in ids}

    def write_goals(self, goals: Mapping[int, int]) -> None:
        if not goals:
            return
        self._ensure_configured()
        self._rdwr(*frame_messages(self.address, {ch: (0, self.counts(v, ch)) for ch, v in goals.items()}))
        self._last_goal.update(goals)
        self._record(goals, "goal")

    def read_positions(self, ids: Iterable[int]) -> dict[int, int | None]:
        """The pulse each channel generates (0: none), read back: MODE1, then the channels' LED
        registers in one auto-increment read (two transfers: the Raspberry Pi's controller takes
        one read per transfer, the last). A board asleep or waiting for a restart generates no
        pulses, whatever its registers say."""
        from smbus2 import i2c_msg

        ids = list(ids)
        if not ids:
            return {}
        first, last = min(ids), max(ids)
        leds = i2c_msg.read(self.address, 4 * (last - first + 1))
        try:
            mode1 = self._read(MODE1)
            if not self._running_as_configured(mode1):
                return {i: 0 for i in ids}       # not auto-incrementing: a block read is not ours
            self._rdwr(i2c_msg.write(self.address, [LED0_ON_L + 4 * first]), leds)
        except BusFault:
            return {i: None for i in ids}
        data = list(leds)
        return {i: self._pulse_us(*data[4 * (i - first):4 * (i - first) + 4]) for i in ids}

    def set_torque(self, ids: Iterable[int], on: bool) -> None:
        ids = list(ids)
        if on:
            goals = {i: self._last_goal[i] for i in ids if i in self._last_goal}
            if goals:
                self.write_goals(goals)
            return
        if not ids:
            return
        self._ensure_configured()
        # Full OFF (bit 12 of the OFF count): the servo gets no pulses and goes limp.
        self._rdwr(*frame_messages(self.address, {ch: (0, FULL << 8) for ch in ids}))
        self._record({i: 0 for i in ids}, "torque")

    def set_speed(self, ids: Iterable[int], units_per_s: float | None) -> None:
        """The board has no speed limit: the stream's software limit is the only one."""

    # ---- streaming --------------------------------------------------------------------------
    def prepare_streaming(self, ids: Iterable[int], rate_hz: float) -> None:
        self._ids = list(ids)
        self._rate_hz = float(rate_hz)
        self._ensure_configured()

    def service(self, frame: int, budget_s: float = float("inf")) -> dict[int, int] | None:
        """Every 1/telemetry_hz: is the board still configured? A power-on state read back means it
        restarted (brown-out): its outputs are off, which ends the run. I2C is synchronous, so this
        is one short blocking transfer (write MODE1's address, read one byte: ~0.4 ms at 100 kHz)."""
        if not self._ids or self.telemetry_hz <= 0:
            return None
        every = max(1, round(self._rate_hz / self.telemetry_hz))
        if frame % every:
            return None
        self.counters["telemetry_reads"] += 1
        mode1 = self._read(MODE1)
        if not self._running_as_configured(mode1):
            self._configured = False
            state = "asleep" if mode1 & SLEEP else "outputs stopped" if mode1 & RESTART else "auto-increment off"
            raise BusFault(f"bus {self.port_name}: the board restarted (MODE1 0x{mode1:02X}: {state}, "
                           f"pulses stopped): power loss or brown-out", None, "reset")
        return None

    def recover(self) -> None:
        """Set the board up again if it restarted (the shutdown's first step); never raises."""
        if self._bus is None:
            return
        try:
            if not self._running_as_configured(self._read(MODE1)):
                self._configured = False
            self._ensure_configured()
        except BusFault:
            pass                                 # gone: the shutdown finds nobody answering

    def telemetry_stats(self) -> dict[str, int]:
        return dict(self.counters)
