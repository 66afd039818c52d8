"""The small interface every bus driver implements (Dynamixel, Feetech, Maestro, SSC-32).

Values are device units (ticks, quarter-microseconds, microseconds) keyed by servo id/channel.
Drivers never clamp or calibrate: that is `calib`'s job, done before values reach a driver.
"""

from __future__ import annotations

import os
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Mapping
from typing import Any

from animatronic.errors import FaultError
from animatronic.tracefile import VOICE_START, TraceRecorder, write_trace_csv

try:  # pyserial raises SerialException (an OSError) on write, termios.error from tcflush/ioctl
    import termios
    PORT_ERRORS: tuple[type[BaseException], ...] = (OSError, termios.error)
except ImportError:  # not POSIX
    PORT_ERRORS = (OSError,)


class Bus(ABC):
    """One open connection to a servo bus."""

    #: True where the device reports present positions (Dynamixel, Maestro Get Position, SSC-32 QP).
    has_feedback: bool = False
    #: True where the servo itself can be told to go limp (Dynamixel torque off; hobby servos: pulses off).
    can_release: bool = True

    @abstractmethod
    def close(self) -> None:
        """Close the port. Idempotent."""

    @abstractmethod
    def ping(self, ids: Iterable[int]) -> dict[int, int | None]:
        """Model number (or 0 where the device has none) for each id that answers; None where silent."""

    @abstractmethod
    def write_goals(self, goals: Mapping[int, int]) -> None:
        """Send one frame of goal positions in as few transactions as the device allows."""

    @abstractmethod
    def read_positions(self, ids: Iterable[int]) -> dict[int, int | None]:
        """Present position per id; None for an id that did not answer."""

    @abstractmethod
    def set_torque(self, ids: Iterable[int], on: bool) -> None:
        """Torque on (hold) or off (limp / pulses off)."""

    @abstractmethod
    def set_speed(self, ids: Iterable[int], units_per_s: float | None) -> None:
        """Limit each servo's speed on the device (None or 0 = unlimited)."""

    def __enter__(self) -> "Bus":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# --- Streaming extensions, for the fixed-rate loop. Non-abstract, so a minimal driver still satisfies the ABC. ---

class BusFault(FaultError):
    """A fault on one servo (or the whole bus, `servo_id=None`) detected while streaming.

    The message names the servo; `servo_id` lets the safe shutdown skip the servo that is gone.
    """

    def __init__(self, message: str, servo_id: int | None = None, kind: str = "fault",
                 answering: bool = True) -> None:
        super().__init__(message)
        self.servo_id = servo_id
        self.kind = kind
        #: False when the servo no longer answers (it cannot be brought to neutral).
        self.answering = answering


class DriverTrace:
    """What a driver sent, as trace rows (`animatronic.tracefile`), timed from when it was opened.

    Used for real hardware only: on `--port sim` the simulator records what it received.
    Rows are buffered in memory and written atomically at close, so a crash leaves no half file.
    """

    def __init__(self, path: str | os.PathLike[str], t0: float | None = None) -> None:
        self.path = path
        self.t0 = time.monotonic() if t0 is None else t0
        self._rows = TraceRecorder()

    def record(self, servo: int, command: str, value: int) -> None:
        self._rows.record(time.monotonic() - self.t0, servo, command, int(value))

    def record_at(self, t_monotonic: float, servo: int, command: str, value: int) -> None:
        """A row for a moment that has already passed (the voice's first sample), in time order."""
        self._rows.insert(t_monotonic - self.t0, servo, command, int(value))

    def close(self) -> None:
        write_trace_csv(self._rows.rows(), self.path)


class StreamingBus(Bus):
    """A `Bus` with the hooks the streaming loop uses; drivers override what their device can do."""

    #: servo id -> name, for messages like "servo 'jaw' (id 1)".
    names: dict[int, str]
    trace: DriverTrace | None = None

    #: True where a reported position of 0 means "no pulses" (hobby controllers), not a place.
    zero_is_unknown: bool = False
    #: True where the device ramps to a goal at its own speed limit and reports that ramp, not
    #: the horn (hobby controllers): the session lets the ramp end before lifting the limit.
    ramps_on_device: bool = False
    #: the in-process simulator behind a `--port sim` bus (None on real hardware).
    sim: object | None = None

    @classmethod
    def from_config(cls, port: str, bus_config: Any, names: dict[int, str],
                    trace_path: str | None = None) -> "StreamingBus":
        """Open the bus a robot file's validated `bus:` section describes, on `port` (what
        `animatronic.bus.open_bus` calls, found through the family record's `driver`)."""
        return cls(port, bus_config.baud, names, trace_path=trace_path)  # type: ignore[call-arg]

    def add_closer(self, fn) -> None:
        """Run `fn` after the port is closed (open_bus uses it to stop the simulator)."""
        self.__dict__.setdefault("_closers", []).append(fn)

    def run_closers(self) -> None:
        for fn in reversed(self.__dict__.pop("_closers", [])):
            fn()

    def add_voice_listener(self, fn: Callable[[float], object]) -> None:
        """Also tell `fn` the voice's start (the command layer passes the simulator's mark)."""
        self.__dict__.setdefault("_voice_listeners", []).append(fn)

    def mark_voice_start(self, t_monotonic: float) -> None:
        """The audio's first sample plays at `t_monotonic` (time.monotonic()): time zero of the
        timings. Recorded as the trace row `time_s,0,voice_start,0` (docs/cli.md, Trace CSV), by the driver's
        own trace on real hardware and by the simulator behind `--port sim`."""
        if self.trace is not None:
            self.trace.record_at(t_monotonic, 0, VOICE_START, 0)
        for fn in self.__dict__.get("_voice_listeners", []):
            fn(t_monotonic)

    def known_position(self, value: int | None) -> bool:
        """Whether a value from read_positions says where the servo is."""
        return value is not None and not (self.zero_is_unknown and value == 0)

    def who(self, servo_id: int | None) -> str:
        if servo_id is None:
            return "bus"
        name = getattr(self, "names", {}).get(servo_id)
        return f"servo '{name}' (id {servo_id})" if name else f"servo id {servo_id}"

    def keep_within(self, limits: Mapping[int, tuple[int, int]]) -> None:
        """The limits the streaming session's safety stage keeps goals inside, {id: (lo, hi)} in
        the device units the goals come in, given once the bus is open. A device that takes those
        units exactly needs nothing (the stage already keeps every goal inside); one that rounds
        them onto a coarser grid of its own (the PCA9685's 4096 counts a period) rounds toward
        the inside with them."""

    def prepare_streaming(self, ids: Iterable[int], rate_hz: float) -> None:
        """Device settings for streaming (return delay, watchdog...). Called once, before the
        positions are read. A device whose settings need torque off switches it off here
        (Dynamixel EEPROM); hobby controllers keep their pulses: stopping them would throw away
        the one thing they know, the pulse the servo is holding."""

    def service(self, frame: int) -> dict[int, int] | None:
        """Called after every frame's write: telemetry and fault checks where the bus has time.

        Returns present positions when it read them this frame; raises `BusFault` on a fault.
        """
        return None

    def held_goals(self) -> dict[int, int]:
        """Servos found holding somewhere other than the last goal sent, because they refused
        goals for a while (a tripped watchdog, now re-armed): {id: where it holds}, reported
        once. The streaming loop makes that its pose, so its next goal is one speed step away."""
        return {}

    def recover(self) -> None:
        """Make the port usable after a transaction was cut short (Ctrl-C, fault mid-read)."""

    def begin_frames(self, ids: Iterable[int], *, watchdog: bool = True) -> None:
        """A run of fixed-rate frames starts (e.g. arm the watchdog, SSC-32 timed moves).
        `watchdog=False`: not the servos' own stop-on-silence (the shutdown's approach)."""

    def end_frames(self, ids: Iterable[int]) -> None:
        """The run of frames is over (e.g. disarm the watchdog, so a held pose stays held)."""

    def hold(self, ids: Iterable[int]) -> None:
        self.set_torque(ids, True)

    def release(self, ids: Iterable[int]) -> None:
        self.set_torque(ids, False)

    def answering(self, ids: Iterable[int]) -> list[int]:
        """The ids that answer a ping right now (all of them on a bus without feedback)."""
        return [i for i, model in self.ping(ids).items() if model is not None]

    def scan(self, ids: Iterable[int]) -> dict[int, int]:
        """A bus scan (`check --scan`): {id: model number} for each of `ids` that answers. A
        driver whose bus has a faster way (a broadcast ping) overrides this."""
        return {i: m for i, m in self.ping(ids).items() if m is not None}

    def read_position_limits(self, ids: Iterable[int]) -> dict[int, tuple[int, int]] | None:
        """The position limits each servo itself holds (Dynamixel's control table): {id: (lo, hi)},
        an id missing where they could not be read; None where the devices hold no such limits."""
        return None

    def telemetry_stats(self) -> dict[str, int]:
        """Counters of ridden-out trouble (dropped / corrupted replies), for the end-of-run report."""
        return {}


def port_error(e: BaseException) -> str:
    """pyserial's "could not open port X: [Errno 2] ...: 'X'" as just "No such file or directory"."""
    errno = getattr(e, "errno", None)
    if isinstance(errno, int) and errno > 0:
        return os.strerror(errno)
    return str(e)


def port_gone(port: str, e: BaseException) -> "BusFault":
    """The fault of a port that stopped working (USB adapter unplugged, pty closed): exit 1."""
    text = port_error(e) if isinstance(e, OSError) else (e.args[-1] if e.args else str(e))
    return BusFault(f"bus {port}: input/output failed: {text}", None, "bus", answering=False)


def serial_ports() -> list[str]:
    """The serial ports this machine has (pyserial's list_ports), as "device (description)"."""
    try:
        from serial.tools import list_ports
        found = sorted(list_ports.comports(), key=lambda p: p.device)
    except Exception:  # noqa: BLE001 - a listing that fails must not hide the real error
        return []
    return [p.device + (f" ({p.description})" if p.description and p.description != "n/a" else "")
            for p in found]


def open_failure(port: str, e: BaseException) -> "BusError":
    """The error of a port that does not open, with the serial ports that do exist: the usual
    mistake is a wrong name (/dev/ttyUSB1 for /dev/ttyUSB0, an adapter that enumerated as ACM)."""
    from animatronic.errors import BusError
    ports = serial_ports()
    listing = ("; serial ports here: " + ", ".join(ports)) if ports else "; no serial ports found here"
    return BusError(f"bus.port: cannot open {port}: {port_error(e)}{listing}")
