"""NXP PCA9685 16-channel 12-bit PWM controller, register level (docs/hardware.md#pca9685).

What is modelled, from the datasheet's register description as the Adafruit, Linux and NetBSD
drivers use it:

- the register file: MODE1 (0x00), MODE2 (0x01), SUBADR1-3, ALLCALLADR, LEDn_ON_L/ON_H/OFF_L/OFF_H
  at 0x06 + 4n (n = 0..15), ALL_LED_ON_L..ALL_LED_OFF_H (0xFA-0xFD: written to every channel,
  read back as 0), PRE_SCALE (0xFE), TESTMODE (0xFF); reserved addresses read 0, writes ignored;
- the register pointer: a write's first byte sets it; with MODE1.AI (0x20) it steps after every
  byte read or written (0xFF rolls over to 0x00), without AI every byte goes to the same register;
- power-on state: MODE1 0x11 (SLEEP | ALLCALL), MODE2 0x04 (OUTDRV), PRE_SCALE 0x1E (200 Hz),
  every channel's full-ON and full-OFF bits set (full OFF wins: every output off);
- SLEEP (MODE1 0x10): the oscillator is off and no output pulses; PRE_SCALE can only be written
  while it is set (a write while awake is ignored). Clearing it starts the oscillator, which needs
  `WAKE_S` (500 µs) to be stable: outputs pulse from then on;
- RESTART (MODE1 0x80): set by the chip when it is put to sleep with outputs running; those
  outputs then stay stopped after waking until 1 is written to RESTART (at least `WAKE_S` after
  waking; earlier it is ignored) or a PWM register is written; writing 0 does nothing;
- full ON (bit 4 of LEDn_ON_H) and full OFF (bit 4 of LEDn_OFF_H), full OFF taking precedence;
- the pulse: high from the ON count to the OFF count of a 4096-count period, one tick being
  (PRE_SCALE + 1) / f_osc; `oscillator_hz` is the chip's real clock (nominally 25 MHz, 23-27 MHz
  on real boards), so a driver that assumes 25 MHz on a fast chip sends short pulses;
- when a new value reaches an output: with MODE2.OCH = 0 (the default) the registers written in
  a transaction take effect at its STOP, and the output changes at the start of the next PWM
  period (the datasheet updates at the end of the low time, to avoid glitches); OCH = 1 (update
  on ACK) is treated the same way, per transaction.

Not simulated: the external clock (EXTCLK is stored, the internal oscillator still runs), the
sub-addresses and All Call address (only the board's own address answers), the software reset
general call, output inversion/OE pin (INVRT, OUTNE), TESTMODE.

Each `Pca9685Output` is what a hobby servo plugged into that channel sees: `pulse_at(t)` (µs, or
None while no pulses come), the same shape as the Maestro and SSC-32 channels
(`firmware_sim.hobby.PulseSource`), kept as a timeline of changes so the servo can follow each
change at the moment it reaches the pin.
"""

from __future__ import annotations

import bisect

MODE1, MODE2, SUBADR1, SUBADR2, SUBADR3, ALLCALLADR = 0x00, 0x01, 0x02, 0x03, 0x04, 0x05
LED0_ON_L = 0x06
LED15_OFF_H = 0x45
ALL_LED_ON_L, ALL_LED_OFF_H = 0xFA, 0xFD
PRE_SCALE, TESTMODE = 0xFE, 0xFF

RESTART, EXTCLK, AI, SLEEP, ALLCALL = 0x80, 0x40, 0x20, 0x10, 0x01
OCH, OUTDRV = 0x08, 0x04
FULL = 0x10                 # bit 4 of LEDn_ON_H (full ON) and of LEDn_OFF_H (full OFF)

CHANNELS = 16
COUNTS = 4096
NOMINAL_OSC_HZ = 25_000_000.0
WAKE_S = 500e-6
PRESCALE_MIN = 3

POWER_ON = {MODE1: SLEEP | ALLCALL, MODE2: OUTDRV, SUBADR1: 0xE2, SUBADR2: 0xE4, SUBADR3: 0xE8,
            ALLCALLADR: 0xE0, PRE_SCALE: 0x1E}


def led_base(channel: int) -> int:
    return LED0_ON_L + 4 * channel


class Pca9685Output:
    """One output pin: a timeline of (time, pulse µs or None) changes, as the servo sees them."""

    def __init__(self) -> None:
        self.times: list[float] = [float("-inf")]
        self.values: list[float | None] = [None]
        self.commanded: float | None = None    # the pulse the registers ask for (None: off)

    def change(self, at: float, value: float | None) -> None:
        """From `at` on the pin carries `value`; a change scheduled later than `at` is superseded."""
        k = bisect.bisect_left(self.times, at)
        del self.times[k:], self.values[k:]
        if self.values and self.values[-1] == value:
            return
        self.times.append(at)
        self.values.append(value)

    def pulse_at(self, t: float) -> float | None:
        return self.values[bisect.bisect_right(self.times, t) - 1]

    def changes_after(self, t: float, until: float) -> list[tuple[float, float | None]]:
        """The changes in (t, until], in time order."""
        k = bisect.bisect_right(self.times, t)
        return [(self.times[i], self.values[i]) for i in range(k, len(self.times)) if self.times[i] <= until]

    def ramping(self, t: float) -> bool:
        return self.times[-1] > t

    def target(self) -> int:
        return 0 if self.commanded is None else round(self.commanded)

    def forget_before(self, t: float) -> None:
        """Drop the history before `t` (the servo has followed it); keeps the value in force at t."""
        k = bisect.bisect_right(self.times, t) - 1
        if k > 0:
            del self.times[:k], self.values[:k]


class Pca9685Chip:
    """The register file, the oscillator and the 16 outputs of one PCA9685.

    `write(data, now)` / `read(n, now)` are one I2C message each (the first byte of a write sets
    the register pointer); `stop(now)` is the STOP that ends a transaction. Times are the
    simulator's clock (seconds)."""

    def __init__(self, oscillator_hz: float = NOMINAL_OSC_HZ, on_goal=None) -> None:
        self.oscillator_hz = float(oscillator_hz)
        self.outputs = [Pca9685Output() for _ in range(CHANNELS)]
        #: on_goal(now, channel, pulse_us or None): a channel's registers were written (the trace)
        self.on_goal = on_goal or (lambda now, channel, value: None)
        self.early_restarts = 0               # RESTART writes ignored: less than WAKE_S after waking
        self.ignored_prescale_writes = 0      # PRE_SCALE written while awake
        self.power_on(0.0)

    # -- state ----------------------------------------------------------------------------------
    def power_on(self, now: float) -> None:
        """Power-on reset: registers to their defaults, asleep, every output off."""
        self.regs = bytearray(256)
        for address, value in POWER_ON.items():
            self.regs[address] = value
        for ch in range(CHANNELS):
            self.regs[led_base(ch) + 1] = FULL
            self.regs[led_base(ch) + 3] = FULL
        self.pointer = 0
        self.restart_pending = False
        self.awake_at: float | None = None    # when the oscillator started (None: asleep)
        self._dirty: set[int] = set()
        for out in self.outputs:
            out.change(now, None)
            out.commanded = None

    @property
    def prescale(self) -> int:
        return self.regs[PRE_SCALE]

    @property
    def period_s(self) -> float:
        return COUNTS * (self.prescale + 1) / self.oscillator_hz

    @property
    def tick_us(self) -> float:
        return (self.prescale + 1) * 1e6 / self.oscillator_hz

    def running(self, now: float) -> bool:
        """The oscillator is on and stable, and the outputs are not held for a RESTART."""
        return (self.awake_at is not None and now >= self.awake_at + WAKE_S
                and not self.restart_pending)

    def channel_pulse(self, ch: int) -> float | None:
        """The pulse (µs) channel `ch`'s registers ask for; None for no pulses (full OFF, full ON:
        a constant level is no servo pulse, or a zero-length pulse)."""
        on_l, on_h, off_l, off_h = self.regs[led_base(ch):led_base(ch) + 4]
        if off_h & FULL or on_h & FULL:
            return None
        ticks = (((off_h & 0x0F) << 8 | off_l) - ((on_h & 0x0F) << 8 | on_l)) % COUNTS
        return ticks * self.tick_us if ticks else None

    # -- I2C messages ---------------------------------------------------------------------------
    def write(self, data: bytes, now: float) -> None:
        if not data:
            return
        self.pointer = data[0]
        for byte in data[1:]:
            self._write_register(self.pointer, byte, now)
            self._step_pointer()

    def read(self, n: int, now: float) -> bytes:
        out = bytearray()
        for _ in range(n):
            out.append(self._read_register(self.pointer, now))
            self._step_pointer()
        return bytes(out)

    def stop(self, now: float) -> None:
        """The transaction's STOP: the PWM registers written take effect (MODE2.OCH = 0)."""
        written, self._dirty = sorted(self._dirty), set()
        if written:
            self.restart_pending = False    # a PWM register written then STOP restarts the outputs
        self._update_outputs(now)
        for ch in written:
            self.on_goal(now, ch, self.outputs[ch].commanded)

    def _step_pointer(self) -> None:
        if self.regs[MODE1] & AI:
            self.pointer = (self.pointer + 1) & 0xFF

    def _read_register(self, address: int, now: float) -> int:
        if address == MODE1:
            value = self.regs[MODE1] & ~RESTART & 0xFF
            return value | (RESTART if self.restart_pending else 0)
        if ALL_LED_ON_L <= address <= ALL_LED_OFF_H or LED15_OFF_H < address < ALL_LED_ON_L:
            return 0                         # write-only, or reserved
        return self.regs[address]

    def _write_register(self, address: int, value: int, now: float) -> None:
        if address == MODE1:
            self._write_mode1(value, now)
        elif address == PRE_SCALE:
            if self.regs[MODE1] & SLEEP:
                self.regs[PRE_SCALE] = max(PRESCALE_MIN, value)   # the chip forces values below 3 to 3
            else:
                self.ignored_prescale_writes += 1
        elif LED0_ON_L <= address <= LED15_OFF_H:
            self.regs[address] = value
            self._dirty.add((address - LED0_ON_L) // 4)
        elif ALL_LED_ON_L <= address <= ALL_LED_OFF_H:
            offset = address - ALL_LED_ON_L
            for ch in range(CHANNELS):
                self.regs[led_base(ch) + offset] = value
                self._dirty.add(ch)
        elif address <= ALLCALLADR or address == TESTMODE:
            self.regs[address] = value
        # reserved addresses: ignored

    def _write_mode1(self, value: int, now: float) -> None:
        old = self.regs[MODE1]
        going_to_sleep = bool(value & SLEEP) and not old & SLEEP
        waking = not value & SLEEP and bool(old & SLEEP)
        if going_to_sleep:
            if self.running(now) and any(self.channel_pulse(ch) is not None for ch in range(CHANNELS)):
                self.restart_pending = True
            self.awake_at = None
        if waking:
            self.awake_at = now
        if value & RESTART and not value & SLEEP and not waking:
            if self.awake_at is not None and now >= self.awake_at + WAKE_S:
                self.restart_pending = False
            else:
                self.early_restarts += 1
        # EXTCLK is sticky (only a reset clears it); RESTART is the chip's to set.
        self.regs[MODE1] = (value & ~RESTART & 0xFF) | (old & EXTCLK)
        self._update_outputs(now)

    # -- outputs --------------------------------------------------------------------------------
    def next_period_start(self, now: float) -> float:
        """The first PWM period boundary after `now` (the counter runs from the oscillator's start)."""
        start = self.awake_at + WAKE_S       # type: ignore[operator]
        if now < start:
            return start
        k = int((now - start) / self.period_s) + 1
        return start + k * self.period_s

    def _update_outputs(self, now: float) -> None:
        """Every output's pin from now on: its registers' pulse from the next period (the counter
        keeps its phase), or no pulses at once when the chip stops."""
        running = self.running(now)
        # Awake but waiting for the oscillator (or a restart due at WAKE_S): outputs start then.
        starts = self.awake_at is not None and not self.restart_pending
        for ch, out in enumerate(self.outputs):
            pulse = out.commanded = self.channel_pulse(ch)
            if running:
                out.change(self.next_period_start(now), pulse)
            elif starts:
                out.change(now, None)
                out.change(self.awake_at + WAKE_S, pulse)   # type: ignore[operator]
            else:
                out.change(now, None)
