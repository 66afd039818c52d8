"""The simulated PCA9685 board on its I2C bus: the chip model, its servos, faults, trace and clock.

A PCA9685 is reached through the kernel's i2c-dev (`/dev/i2c-N`), which nothing in user space can
stand in for (smbus2 refuses any file that does not answer the I2C_FUNCS ioctl), so this simulator
has no pseudo-terminal: it hands the driver an SMBus-shaped transport (`SimI2CBus`: `i2c_rdwr`,
`read_byte_data`, `write_byte_data`, `write_i2c_block_data`, `close`, as `smbus2.SMBus` has them)
in the same process. It takes a combined transfer (`i2c_rdwr`) only with its one read message last,
as the Raspberry Pi's I2C controller does (i2c-bcm2835 refuses others with EOPNOTSUPP). Each
transfer takes the bus time of its bytes at the I2C clock (9 bits a byte
plus start and address; 100 kHz by default, the Raspberry Pi's), and takes effect at its STOP.

Behind the chip (`firmware_sim.pca9685`) the same hobby-servo physics as behind the Maestro and
SSC-32 (`firmware_sim.hobby`); each servo follows its pin exactly when the pin changes (at the
start of a PWM period). The trace is the simulator's usual one (`firmware_sim.trace`): `goal`
(µs the chip generates for a channel, at the transaction's STOP), `torque 0` (a channel switched
to full OFF), `present` rows at the stream rate, `brownout` and `unplug` rows.

Faults (`--faults`, the grammar of `firmware_sim.faults`): `unplug=ADDRESS@T` with the board's
I2C address (64 = 0x40; the channels are 0-15, so the two never meet) takes the board off the bus:
it loses power, its outputs stop, and every transfer fails with EREMOTEIO (the error i2c-dev gives
when nobody acknowledges the address); `replug=ADDRESS` (scenario) powers it up again from reset.
`unplug=CH@T` pulls one servo's plug: the board cannot tell. `brownout=T` is a power-on reset of
the chip (asleep, every output off). `drop=P` makes a transfer fail (no acknowledge) with
probability P, as noise on a long bus does. Hobby servos report no overload or overheating, and
an I2C bus has no replies to corrupt or delay: those faults are refused.
"""

from __future__ import annotations

import ctypes
import errno
import heapq
import math
import os
import threading
import time
from collections.abc import Callable, Sequence

from animatronic.errors import ConfigError
from animatronic.tracefile import TraceRecorder, TraceRow, write_trace_csv
from firmware_sim.family import SimFirmware
from firmware_sim.faults import FaultDice, FaultSpec, parse_faults
from firmware_sim.hobby import HOBBY_MODELS, HobbyServo, canonical_model, check_models
from firmware_sim.pca9685 import CHANNELS, NOMINAL_OSC_HZ, Pca9685Chip, Pca9685Output
from firmware_sim.servo import SimContext, SimServo, SimServoSpec
from firmware_sim.simbase import SimBusApi, check_trace_dir
from firmware_sim.wire import Wire

I2C_M_RD = 0x0001
DEFAULT_ADDRESS = 0x40
DEFAULT_I2C_HZ = 100_000
#: Bits on the bus per byte (8 data + ACK); each message adds a (repeated) start and its address byte.
BITS_PER_BYTE = 9
PULSE_RANGE_US = (500, 2500)


class Pca9685Servo(HobbyServo):
    """A hobby servo on a PCA9685 pin: it follows each change of the pin at the moment it happens."""

    channel: Pca9685Output

    def advance(self, t: float) -> None:
        m = self.motion
        if t <= m.t:
            return
        for at, value in self.channel.changes_after(m.t, t):
            m.advance(at)
            m.drive(value)
        m.advance(t)


class SimI2CBus:
    """The simulator's stand-in for `smbus2.SMBus(n)`: the same calls, on the simulated board."""

    def __init__(self, sim: "Pca9685Simulator") -> None:
        self.sim = sim
        self.closed = False

    def _transfer(self, messages: list[tuple[int, bool, bytes | int]]) -> list[bytes]:
        if self.closed:
            raise OSError(errno.EBADF, os.strerror(errno.EBADF))
        return self.sim.transfer(messages)

    def i2c_rdwr(self, *msgs) -> None:
        """Combined transaction (repeated starts, one STOP): smbus2 `i2c_msg` objects, whose read
        buffers are filled in place as the kernel fills them."""
        plan = [(m.addr, bool(m.flags & I2C_M_RD), m.len if m.flags & I2C_M_RD else bytes(list(m)))
                for m in msgs]
        if any(is_read for _, is_read, _ in plan[:-1]):
            # The Raspberry Pi's controller (i2c-bcm2835) takes one read per transfer, the last.
            raise OSError(errno.EOPNOTSUPP, os.strerror(errno.EOPNOTSUPP))
        replies = iter(self._transfer(plan))
        for m, (_, is_read, _) in zip(msgs, plan):
            if is_read:
                data = next(replies)
                ctypes.memmove(m.buf, data, len(data))

    def write_byte_data(self, i2c_addr: int, register: int, value: int, force: bool | None = None) -> None:
        self._transfer([(i2c_addr, False, bytes((register, value)))])

    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        return self._transfer([(i2c_addr, False, bytes((register,))), (i2c_addr, True, 1)])[0][0]

    def write_i2c_block_data(self, i2c_addr: int, register: int, data: Sequence[int],
                             force: bool | None = None) -> None:
        if len(data) > 32:           # smbus2's own check (I2C_SMBUS_BLOCK_MAX)
            raise ValueError("Data length cannot exceed 32 bytes")
        self._transfer([(i2c_addr, False, bytes((register, *data)))])

    def close(self) -> None:
        self.closed = True


class Pca9685Simulator(SimBusApi):
    """A running simulated PCA9685 with hobby servos on its channels. Use `start_pca9685_sim`."""

    kind = "pca9685"

    def __init__(self, servos: Sequence[SimServoSpec], *, address: int = DEFAULT_ADDRESS,
                 oscillator_hz: float = NOMINAL_OSC_HZ, i2c_hz: float = DEFAULT_I2C_HZ,
                 faults: str | FaultSpec | None = None, trace_path: str | os.PathLike[str] | None = None,
                 stream_rate_hz: float = 100.0,
                 events: Sequence[tuple[float, Callable[["Pca9685Simulator"], None]]] = ()) -> None:
        if not servos:
            raise ConfigError("the simulated bus needs at least one servo")
        if not (stream_rate_hz > 0 and math.isfinite(stream_rate_hz)):
            raise ConfigError(f"stream rate {stream_rate_hz}: must be a finite number > 0 Hz")
        if not (i2c_hz > 0 and math.isfinite(i2c_hz)):
            raise ConfigError(f"I2C clock {i2c_hz}: must be a finite number > 0 Hz")
        self.address = int(address)
        self.byte_s = BITS_PER_BYTE / float(i2c_hz)
        self.stream_rate_hz = float(stream_rate_hz)
        self.fault_spec = faults if isinstance(faults, FaultSpec) else parse_faults(faults)
        self.dice = FaultDice(self.fault_spec)
        self.trace_path = trace_path
        check_trace_dir(trace_path)
        self.trace = TraceRecorder()
        self.ctx = SimContext(self.trace)
        self.lock = self.ctx.lock
        self._check(servos)
        self.chip = Pca9685Chip(oscillator_hz, on_goal=self._record_goal)
        self.vanished = False
        self.transfers = 0
        self.failed_transfers = 0
        self._servos: dict[int, SimServo] = {
            s.id: Pca9685Servo(self.ctx, s, self.chip.outputs[s.id], 1.0) for s in servos}
        self.port = "sim"
        self.error: BaseException | None = None

        self._wakeup = threading.Condition(self.lock)
        self._start_timers(events)
        self.ctx.wake = self._wake
        self._running = True
        self._stopped = False
        self._thread = threading.Thread(target=self._serve, name="sim-pca9685", daemon=True)
        self._thread.start()

    # -- construction ---------------------------------------------------------------------------
    def _check(self, servos: Sequence[SimServoSpec]) -> None:
        if not 0x40 <= self.address <= 0x7F:
            raise ConfigError(f"I2C address 0x{self.address:02X}: a PCA9685 answers at 0x40-0x7F")
        seen: set[int] = set()
        for spec in servos:
            if isinstance(spec.id, bool) or not isinstance(spec.id, int) or not 0 <= spec.id < CHANNELS:
                raise ConfigError(f"channel {spec.id}: must be an integer 0-{CHANNELS - 1} on a pca9685 bus")
            if spec.id in seen:
                raise ConfigError(f"channel {spec.id}: given twice")
            seen.add(spec.id)
            if canonical_model(spec.model) is None:
                raise ConfigError(f"channel {spec.id}: unknown hobby servo model '{spec.model}' "
                                  f"(known: {', '.join(HOBBY_MODELS)})")
            if spec.hard_stops is not None and not spec.hard_stops[0] <= spec.hard_stops[1]:
                raise ConfigError(f"channel {spec.id}: hard_stops must be [lo, hi] with lo <= hi")
            lo, hi = PULSE_RANGE_US
            if spec.position is not None and not lo <= spec.position <= hi:
                raise ConfigError(f"channel {spec.id}: start position {spec.position} is outside what a "
                                  f"{spec.model} can reach ({lo}..{hi})")
        spec = self.fault_spec
        for key in ("corrupt", "delay_ms", "late"):
            if getattr(spec, key):
                raise ConfigError(f"--faults: {key.split('_')[0]}: an I2C bus has no replies to "
                                  "corrupt or delay (drop=P fails whole transfers; unplug=ADDRESS@T "
                                  "takes the board off the bus)")
        for fault in spec.timed:
            if fault.kind in ("overload", "overheat"):
                raise ConfigError(f"--faults: {fault.kind}: hobby servos on a pca9685 report no hardware "
                                  "errors (use unplug= or brownout=)")
            if fault.servo is not None and fault.servo not in seen and fault.servo != self.address:
                raise ConfigError(f"--faults: {fault.kind}={fault.servo}@{fault.at_s:g}: no servo {fault.servo} "
                                  f"on the bus, nor the board's address {self.address} "
                                  f"(channels: {','.join(map(str, sorted(seen)))})")

    # -- the I2C side ---------------------------------------------------------------------------
    def transfer(self, messages: list[tuple[int, bool, bytes | int]]) -> list[bytes]:
        """One combined transaction: (address, is_read, bytes to write | bytes to read) messages,
        one STOP at the end. Blocks for the transaction's bus time; raises OSError(EREMOTEIO) when
        the address is not acknowledged."""
        n_bytes = sum(1 + (m[2] if m[1] else len(m[2])) for m in messages)   # type: ignore[arg-type]
        with self.lock:
            self.transfers += 1
            dropped = self.fault_spec.drop and self.dice.apply(b"\0")[0] is None
            acked = not self.vanished and all(m[0] == self.address for m in messages) and not dropped
            if not acked:
                self.failed_transfers += 1
        # The bus time passes in the caller's thread, as the kernel's ioctl blocks it.
        time.sleep(n_bytes * self.byte_s if acked else self.byte_s)
        if not acked:
            raise OSError(errno.EREMOTEIO, os.strerror(errno.EREMOTEIO))
        replies = []
        with self.lock:
            now = self.now()
            for _, is_read, payload in messages:
                if is_read:
                    replies.append(self.chip.read(int(payload), now))    # type: ignore[arg-type]
                else:
                    self.chip.write(payload, now)                        # type: ignore[arg-type]
            self.chip.stop(now)
        return replies

    @property
    def transport(self) -> SimI2CBus:
        """A fresh SMBus-shaped handle on this bus (as `smbus2.SMBus(n)` opens one)."""
        return SimI2CBus(self)

    def _record_goal(self, now: float, channel: int, pulse: float | None) -> None:
        if channel in self._servos:
            if pulse is None:
                self.trace.record(now, channel, "torque", 0)
            else:
                self.trace.record(now, channel, "goal", round(pulse))

    # -- API (the rest is firmware_sim.simbase.SimBusApi's, the same as firmware_sim.Simulator's) --
    def trace_rows(self) -> list[TraceRow]:
        return self.trace.rows()

    def trigger(self, kind: str, servo: int | None = None) -> None:
        """unplug / replug a servo (its channel) or the board (its address), or brownout."""
        with self.lock:
            now = self.now()
            for s in self._servos.values():
                s.advance(now)
            if kind == "brownout":
                self.brownout()
            elif kind in ("unplug", "replug") and servo == self.address and servo not in self._servos:
                self.vanished = kind == "unplug"
                self.chip.power_on(now)          # off the bus means unpowered: back from reset
                self.trace.record(now, -1, "unplug", int(self.vanished))
            elif kind == "unplug":
                self.servo(servo).unplug()       # type: ignore[arg-type]
                self.trace.record(now, servo, "unplug", 1)   # type: ignore[arg-type]
            elif kind == "replug":
                self.servo(servo).replug()       # type: ignore[arg-type]
                self.trace.record(now, servo, "unplug", 0)   # type: ignore[arg-type]
            else:
                raise ValueError(f"{kind}: hobby servos on a PCA9685 report no hardware errors")

    def brownout(self) -> None:
        """The board's supply dips: a power-on reset (asleep, every output off)."""
        with self.lock:
            now = self.now()
            for s in self._servos.values():
                s.advance(now)
            self.chip.power_on(now)
            self.trace.record(now, -1, "brownout", 0)

    def stop(self) -> None:
        if self._stopped:
            return
        self._stopped = True
        with self.lock:
            self._running = False
            self._wakeup.notify_all()
        self._thread.join(timeout=5.0)
        if self.trace_path is not None:
            write_trace_csv(self.trace_rows(), self.trace_path)

    def __enter__(self) -> "Pca9685Simulator":
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- clock ----------------------------------------------------------------------------------
    def _wake(self) -> None:
        with self.lock:
            self._wakeup.notify_all()

    def _sample(self) -> None:
        now = self.now()
        for ident, s in self._servos.items():
            s.advance(now)
            self.trace.record(now, ident, "present", s.reported_position())
        for out in self.chip.outputs:
            out.forget_before(now)
        self._next_sample(now)

    def _serve(self) -> None:
        try:
            with self.lock:
                while self._running:
                    now = self.now()
                    while self._timers and self._timers[0][0] <= now:
                        _, _, action = heapq.heappop(self._timers)
                        action()
                    timeout = self._timers[0][0] - self.now() if self._timers else 0.05
                    if timeout > 0:
                        self._wakeup.wait(min(timeout, 0.05))
        except Exception as e:  # surfaced through .error, like the serial simulator's
            self.error = e


class Pca9685Sim(SimFirmware):
    """The `pca9685` family's simulated device. It lives in the client's process (`in_process`,
    `start`): the command layer hands the driver its transport. The pseudo-terminal simulator
    (`animatronic sim`) cannot serve it, and says so."""

    zero_is_off = True
    in_process = True
    NO_PTY = ("sim: a PCA9685 is an I2C board, and no pseudo-terminal can stand in for /dev/i2c-N "
              "(smbus2 opens only the kernel's i2c-dev): --port sim on say, stream, check or "
              "calibrate runs its simulated board in the same process (docs/hardware.md#pca9685)")

    def check(self, specs: Sequence[SimServoSpec], protocol: int | None, baud: int) -> int:
        check_models(specs)
        return 0

    def reach(self, spec: SimServoSpec) -> tuple[int, int] | None:
        return PULSE_RANGE_US

    def build(self, ctx: SimContext, wire: Wire, specs: Sequence[SimServoSpec], baud: int,
              protocol: int):
        wire.link.close()              # the pseudo-terminal the simulator opened is of no use
        raise ConfigError(self.NO_PTY)

    def brownout(self, device, servos, ctx, now) -> None:
        """Never built on a pseudo-terminal (see `build`): `Pca9685Simulator.brownout` is it."""

    def start(self, specs: Sequence[SimServoSpec], bus_config, *, faults: str | None = None,
              trace_path: str | None = None, stream_rate_hz: float = 100.0) -> "Pca9685Simulator":
        """The simulated board a robot file's pca9685 `bus:` describes, with these servos."""
        return Pca9685Simulator(specs, address=bus_config.options["address"], faults=faults,
                                trace_path=trace_path, stream_rate_hz=stream_rate_hz,
                                i2c_hz=self.family.sim_baud)


def start_pca9685_sim(servos: Sequence[SimServoSpec] | None = None, **kwargs) -> Pca9685Simulator:
    """Start a simulated PCA9685 (default: one `hobby` servo on channel 0); see `Pca9685Simulator`."""
    if servos is None:
        servos = [SimServoSpec(id=0, model="hobby")]
    return Pca9685Simulator(servos, **kwargs)
