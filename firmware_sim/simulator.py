"""The simulated servo bus: a pty, a firmware, servos, faults and a trace, served by one thread.

The serving loop sleeps in `select` on the pty and a wake-up pipe until bytes arrive, a reply is
due on the simulated wire, a timer fires (timed faults, scenario events, the `present` samples of
the trace) or a partial packet has been quiet long enough to drop. All state is guarded by one
re-entrant lock, shared with the in-process API.
"""

from __future__ import annotations

import heapq
import math
import os
import select
import threading
from collections.abc import Callable, Sequence

import animatronic.families as families
from animatronic.errors import ConfigError
from animatronic.tracefile import TraceRecorder, TraceRow, write_trace_csv
from firmware_sim.faults import FaultDice, FaultSpec, parse_faults
from firmware_sim.pty import PtyLink
from firmware_sim.servo import SimContext, SimServo, SimServoSpec
from firmware_sim.simbase import SimBusApi, check_trace_dir
from firmware_sim.trace import with_voice_mark
from firmware_sim.wire import Wire

KINDS = families.names()
MAX_SLEEP_S = 0.05
#: How much later than its timeout a wait may end before the thread counts as starved of CPU.
STARVED_SLACK_S = 0.002


class Simulator(SimBusApi):
    """A running simulated bus. Use `start_sim(...)`; stop with `.stop()` or a `with` block."""

    def __init__(self, kind: str, servos: Sequence[SimServoSpec], *, protocol: int | None = None,
                 baud: int | None = None, faults: str | FaultSpec | None = None,
                 trace_path: str | os.PathLike[str] | None = None, stream_rate_hz: float = 100.0,
                 events: Sequence[tuple[float, Callable[["Simulator"], None]]] = (),
                 infer_voice: bool = False) -> None:
        family = families.find(kind)
        if family is None:
            raise ConfigError(f"unknown simulated bus kind '{kind}' (known: {', '.join(KINDS)})")
        if not servos:
            raise ConfigError("the simulated bus needs at least one servo")
        if not (stream_rate_hz > 0 and math.isfinite(stream_rate_hz)):
            raise ConfigError(f"stream rate {stream_rate_hz}: must be a finite number > 0 Hz")
        self.kind = kind
        self.family = family
        #: The family's device (`firmware_sim.family.SimFirmware`), named by its record.
        self.firmware = family.firmware_class()(family)
        self.baud = int(family.sim_baud if baud is None else baud)
        if self.baud <= 0:
            raise ConfigError(f"--baud {baud}: must be a positive number of bits per second")
        self.stream_rate_hz = float(stream_rate_hz)
        self.fault_spec = faults if isinstance(faults, FaultSpec) else parse_faults(faults)
        self.trace_path = trace_path
        check_trace_dir(trace_path)
        self.trace = TraceRecorder()
        # A separate process is never told when the voice starts: it takes the stream's first frame.
        self.infer_voice = infer_voice
        self.ctx = SimContext(self.trace)
        self.lock = self.ctx.lock
        self.protocol = self._check_specs(servos, protocol)
        self._check_faults(servos)

        self.link = PtyLink()
        self.wire = Wire(self.link, self.baud, FaultDice(self.fault_spec))
        self._servos: dict[int, SimServo] = {}
        self.device = self._build_device(servos)

        self._wake_r, self._wake_w = os.pipe()
        os.set_blocking(self._wake_w, False)
        self._start_timers(events)

        self.ctx.wake = self._wake
        self._running = True
        self._stopped = False
        self.error: BaseException | None = None
        self._serving = threading.Event()
        self._thread = threading.Thread(target=self._serve, name=f"sim-{kind}", daemon=True)
        self._thread.start()
        # Return only once the loop runs: a client's first packet then meets a listening device
        # (a real bus powers up before the host talks to it).
        self._serving.wait(2.0)

    # -- construction ---------------------------------------------------------------------------
    def _check_specs(self, servos: Sequence[SimServoSpec], protocol: int | None) -> int:
        """The checks every family shares; then the firmware's own (models, protocol, baud)."""
        seen: set[int] = set()
        ids = self.family.ids
        what = ids.sim_word
        for spec in servos:
            if not isinstance(spec.id, int) or not ids.lo <= spec.id <= ids.hi:
                raise ConfigError(f"{what} {spec.id}: must be an integer {ids.lo}-{ids.hi} on a {self.kind} bus")
            if spec.id in seen:
                raise ConfigError(f"{what} {spec.id}: given twice")
            seen.add(spec.id)
            if spec.hard_stops is not None and not spec.hard_stops[0] <= spec.hard_stops[1]:
                raise ConfigError(f"{what} {spec.id}: hard_stops must be [lo, hi] with lo <= hi")
            reach = self.firmware.reach(spec)
            if spec.position is not None and reach is not None and not (
                    reach[0] <= spec.position <= reach[1] or (self.firmware.zero_is_off and spec.position == 0)):
                raise ConfigError(f"{what} {spec.id}: start position {spec.position} is outside what a "
                                  f"{spec.model} can reach ({reach[0]}..{reach[1]})")
        return self.firmware.check(servos, protocol, self.baud)

    def _check_faults(self, servos: Sequence[SimServoSpec]) -> None:
        ids = {s.id for s in servos}
        for fault in self.fault_spec.timed:
            if fault.servo is not None and fault.servo not in ids:
                raise ConfigError(f"--faults: {fault.kind}={fault.servo}@{fault.at_s:g}: no servo {fault.servo} "
                                  f"on the bus (ids: {','.join(map(str, sorted(ids)))})")
            if fault.kind in ("overload", "overheat") and not self.firmware.hardware_errors:
                raise ConfigError(f"--faults: {fault.kind}: hobby servos on a {self.kind} report no hardware "
                                  "errors (use unplug= or brownout=)")

    def _build_device(self, servos: Sequence[SimServoSpec]):
        device, self._servos = self.firmware.build(self.ctx, self.wire, servos, self.baud, self.protocol)
        return device

    # -- API ------------------------------------------------------------------------------------
    @property
    def port(self) -> str:
        """The pseudo-terminal's device path (/dev/pts/N) clients open."""
        return self.link.path

    def trace_rows(self) -> list[TraceRow]:
        rows = self.trace.rows()
        return with_voice_mark(rows) if self.infer_voice else rows

    def trigger(self, kind: str, servo: int | None = None) -> None:
        """Raise a fault now: unplug / replug / overload / overheat (one servo) or brownout (all)."""
        with self.lock:
            now = self.now()
            if kind == "brownout":
                self.brownout()
                return
            target = self.servo(servo)  # type: ignore[arg-type]
            if kind == "unplug":
                target.unplug()
                self.trace.record(now, target.spec.id, "unplug", 1)
            elif kind == "replug":
                target.replug()
                self.trace.record(now, target.spec.id, "unplug", 0)
            elif kind in ("overload", "overheat"):
                target.raise_hardware_error(kind)
            else:
                raise ValueError(f"unknown fault {kind!r}")

    def brownout(self) -> None:
        """Every servo (and the controller) resets: torque off, RAM back to defaults."""
        with self.lock:
            now = self.now()
            for s in self._servos.values():
                s.advance(now)
            self.firmware.brownout(self.device, self._servos, self.ctx, now)

    def stop(self) -> None:
        """Stop serving, close the pty, write the trace file (atomically) if one was asked for."""
        if self._stopped:
            return
        self._stopped = True
        self._running = False
        self._wake()
        self._thread.join(timeout=5.0)
        self.link.close()
        for fd in (self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass
        if self.trace_path is not None:
            write_trace_csv(self.trace_rows(), self.trace_path)

    def __enter__(self) -> "Simulator":
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    # -- serving loop ---------------------------------------------------------------------------
    def _wake(self) -> None:
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass

    def _sample(self) -> None:
        now = self.now()
        for ident, s in self._servos.items():
            s.advance(now)
            self.trace.record(now, ident, "present", s.reported_position())
        self._next_sample(now)

    def _serve(self) -> None:
        self._last_read = self.now()
        self._serving.set()
        try:
            while self._running:
                with self.lock:
                    now = self.now()
                    deadlines = [d for d in (self.wire.next_due(), self.device.partial_deadline(),
                                             self._timers[0][0] if self._timers else None) if d is not None]
                timeout = max(0.0, min([MAX_SLEEP_S] + [d - now for d in deadlines]))
                readable, _, _ = select.select([self.link.master, self._wake_r], [], [], timeout)
                with self.lock:
                    if self._wake_r in readable:
                        os.read(self._wake_r, 4096)
                    # Read whatever came, also while this thread waited for the lock: it must be
                    # heard before the timers below look at the watchdogs.
                    data = self.link.read()
                    got, read_before = self.now(), self._last_read
                    self._last_read = got
                    if data:
                        # Later than the wait allowed since the last read: this thread was starved
                        # of CPU, and the bytes may have come any time since that read.
                        starved = got - read_before > timeout + STARVED_SLACK_S
                        if hasattr(self.device, "arrived"):
                            self.device.arrived = read_before if starved else got
                        self.device.feed(data, got)
                    now = self.now()
                    self.wire.flush(now)
                    while self._timers and self._timers[0][0] <= now:
                        _, _, action = heapq.heappop(self._timers)
                        action()
                    self.wire.flush(self.now())
                    deadline = self.device.partial_deadline()
                    if self.link.master not in readable and deadline is not None and now >= deadline:
                        self.device.drop_partial()   # the line stayed quiet: drop the stale partial packet
        except Exception as e:  # surfaced through .error (the CLI turns it into one error line)
            self.error = e


def start_sim(kind: str = "dynamixel", servos: Sequence[SimServoSpec] | None = None, *, protocol: int | None = None,
              baud: int | None = None, faults: str | FaultSpec | None = None,
              trace_path: str | os.PathLike[str] | None = None, stream_rate_hz: float = 100.0,
              events: Sequence[tuple[float, Callable[[Simulator], None]]] = (),
              infer_voice: bool = False) -> Simulator:
    """Start a simulated bus on a fresh pseudo-terminal; `sim.port` is its device path.

    Without `servos`, one servo with id 1 (channel 0 on a Maestro/SSC-32) of the default model.
    """
    if servos is None:
        family = families.find(kind)
        if family is None:
            raise ConfigError(f"unknown simulated bus kind '{kind}' (known: {', '.join(KINDS)})")
        servos = [SimServoSpec(id=family.sim_id, model=family.sim_model(None))]
    return Simulator(kind, servos, protocol=protocol, baud=baud, faults=faults, trace_path=trace_path,
                     stream_rate_hz=stream_rate_hz, events=events, infer_voice=infer_voice)
