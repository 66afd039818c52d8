"""What both simulated buses (`firmware_sim.simulator.Simulator` on a pseudo-terminal and
`firmware_sim.pca9685_bus.Pca9685Simulator` in the client's process) share: the in-process API the
tests and the command layer use (servos, clock, voice mark, timers) and the start-up checks and
timers behind it. Each bus keeps its own serving loop, wake-up, faults and trace rows."""

from __future__ import annotations

import heapq
import itertools
import os
from collections.abc import Callable, Sequence
from typing import Any

from animatronic.errors import ConfigError
from animatronic.tracefile import VOICE_START, TraceRecorder
from firmware_sim.faults import FaultSpec
from firmware_sim.servo import SimContext, SimServo


def check_trace_dir(trace_path: str | os.PathLike[str] | None) -> None:
    """Refuse a trace file whose folder cannot be written before anything starts (the trace is
    only written at `stop`, when it would be too late to say so)."""
    if trace_path is not None:
        directory = os.path.dirname(os.fspath(trace_path)) or "."
        if not os.path.isdir(directory) or not os.access(directory, os.W_OK):
            raise ConfigError(f"--trace {os.fspath(trace_path)}: no writable directory {directory}")


class SimBusApi:
    """The in-process API of a simulated bus. The bus sets `ctx`, `trace`, `lock`, `_servos`,
    `stream_rate_hz` and `fault_spec`, and defines `_wake`, `_sample` and `trigger`."""

    ctx: SimContext
    trace: TraceRecorder
    lock: Any
    stream_rate_hz: float
    fault_spec: FaultSpec
    _servos: dict[int, SimServo]
    _timers: list[tuple[float, int, Callable[[], None]]]

    def _start_timers(self, events: Sequence[tuple[float, Callable[[Any], None]]]) -> None:
        """The timed faults, the scenario's events and the first `present` sample, on the timer heap."""
        self._timers = []
        self._seq = itertools.count()
        for fault in self.fault_spec.timed:
            self.at(fault.at_s, lambda f=fault: self.trigger(f.kind, f.servo))
        for at_s, action in events:
            self.at(at_s, lambda a=action: a(self))
        self.at(0.0, self._sample)

    def _next_sample(self, now: float) -> None:
        # Schedule on the grid so samples do not drift with loop latency.
        period = 1.0 / self.stream_rate_hz
        next_t = (int(now / period) + 1) * period
        heapq.heappush(self._timers, (next_t, next(self._seq), self._sample))

    def servo(self, ident: int) -> SimServo:
        """The servo built from the spec with this id (Maestro/SSC-32/PCA9685: channel)."""
        try:
            return self._servos[ident]
        except KeyError:
            raise KeyError(f"no simulated servo {ident} (ids: {sorted(self._servos)})") from None

    @property
    def servos(self) -> dict[int, SimServo]:
        return dict(self._servos)

    def now(self) -> float:
        return self.ctx.now()

    def mark_voice_start(self, t_monotonic: float) -> None:
        """The client's audio starts at `t_monotonic` (time.monotonic(), this machine's clock)."""
        self.trace.insert(t_monotonic - self.ctx.t0, 0, VOICE_START, 0)

    def at(self, at_s: float, action: Callable[[], None]) -> None:
        """Run `action` (under the lock, in the serving thread) `at_s` seconds after the start."""
        with self.lock:
            heapq.heappush(self._timers, (at_s, next(self._seq), action))
        self._wake()

    # Defined by each bus.
    def _wake(self) -> None:
        raise NotImplementedError

    def _sample(self) -> None:
        raise NotImplementedError

    def trigger(self, kind: str, servo: int | None = None) -> None:
        raise NotImplementedError
