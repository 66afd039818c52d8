"""What the hobby-servo controllers (Pololu Maestro, Lynxmotion SSC-32) share, over pyserial.

Both are a serial line with separate transmit and receive wires, command a pulse per channel,
report the pulse they generate (0 = pulses off), and cannot tell whether a servo is plugged in.
So they share: the port, the trace of what was sent, blocking queries for setup, and telemetry
that never holds up a frame (a query sent after frame k's write, its reply collected at a later
frame); a controller that goes silent, or whose pulses stop (a reset), is a `BusFault`.
Subclasses say how goals, speed, torque and queries look on their wire.

Neither protocol frames its replies (the Maestro's are bare bytes), so a reply that comes after
its query was given up would be read as the next query's (a late Get Position taken for Get
Errors). The stream's sync is therefore guarded here, see `SerialControllerBus._lose_sync`.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping

from animatronic.bus.base import PORT_ERRORS, BusFault, StreamingBus, DriverTrace, open_failure, port_error, port_gone


def open_serial(port: str, baud: int, timeout_s: float):  # -> serial.Serial
    """Open a serial port (pyserial); a port that fails is a BusError."""
    import serial

    from animatronic.errors import BusError
    try:
        return serial.Serial(port, baudrate=int(baud), timeout=timeout_s, write_timeout=1.0)
    except (serial.SerialException, OSError, ValueError) as e:
        raise open_failure(port, e) from None


#: Tries of a ping before the controller is declared silent.
PING_TRIES = 3
#: A blocking query waits at most this many quiet windows for a line that keeps talking.
QUIET_TRIES = 10


class StreamDesync(Exception):
    """The bytes read cannot be the reply to the query asked (e.g. a Get Errors word with bits set
    that are no error bits): they belong to an earlier, late reply. Never leaves the driver."""


class PendingReply:
    """A query already sent, whose reply is collected later without blocking.

    `poll()` returns the reply once complete, None once it is overdue, `...` meanwhile.
    """

    def __init__(self, n_bytes: int, timeout_s: float, tag: object = None, trusted: bool = True) -> None:
        self.n = n_bytes
        self.deadline = time.monotonic() + timeout_s
        self.tag = tag
        self.trusted = trusted      # False: the first reply after the stream lost its sync
        self.buffer = b""

    def poll(self, ser) -> "bytes | None | type(Ellipsis)":
        waiting = ser.in_waiting
        if waiting:
            self.buffer += ser.read(min(waiting, self.n - len(self.buffer)))
        if len(self.buffer) >= self.n:
            return self.buffer
        return None if time.monotonic() > self.deadline else ...


class SerialControllerBus(StreamingBus):
    """The common half of the Maestro and SSC-32 drivers."""

    has_feedback = True      # the pulse being generated (not the horn's angle)
    can_release = True
    zero_is_unknown = True   # 0 = pulses off: the servo is wherever it was left
    ramps_on_device = True   # Set Speed / S: the reported pulse is the ramp
    #: for messages: "the Maestro stopped answering"
    controller = "controller"
    #: The pulses (device units) the board can generate; any other nonzero reading is not a pulse.
    pulse_range = (1, 65535)

    def __init__(self, port: str, baud: int, names: Mapping[int, str] | None, *,
                 telemetry_hz: float, silent_limit: int, reply_timeout_s: float,
                 trace_path: str | None) -> None:
        self.names = dict(names or {})
        self.port_name = port
        self.telemetry_hz = float(telemetry_hz)
        self.silent_limit = int(silent_limit)
        self._byte_s = 10.0 / int(baud)
        self._reply_timeout_s = reply_timeout_s
        self._ser = open_serial(port, baud, reply_timeout_s)
        self.trace = DriverTrace(trace_path) if trace_path else None
        self._ids: list[int] = []
        self._rate_hz = 100.0
        self._silent = 0                  # consecutive telemetry queries without a reply
        self._count = 0                   # telemetry queries sent
        self._last_goal: dict[int, int] = {}
        self._pending: PendingReply | None = None
        # Sync of the reply stream (see `_lose_sync`): since when the line must have been quiet
        # (None: in sync), whether the next reply is the first after that, and how long "quiet" is:
        # twice the longest reply window, so a reply given up has had time to come and go.
        self._resync_from: float | None = None
        self._untrusted_next = False
        self._quiet_s = 2 * reply_timeout_s
        self.counters = {"telemetry_reads": 0, "missing_replies": 0, "desynced_replies": 0, "stale_bytes": 0}

    # ---- wire -------------------------------------------------------------------------------
    # A port that stops working mid-run (USB adapter unplugged) is a BusFault naming the bus.
    def _send(self, data: bytes) -> None:
        try:
            self._ser.write(data)
        except PORT_ERRORS as e:
            raise port_gone(self.port_name, e) from None

    def _flush_input(self) -> None:
        try:
            self._ser.reset_input_buffer()
        except PORT_ERRORS as e:
            raise port_gone(self.port_name, e) from None

    def _waiting(self) -> int:
        try:
            return self._ser.in_waiting
        except PORT_ERRORS as e:
            raise port_gone(self.port_name, e) from None

    def _poll(self, pending: PendingReply) -> "bytes | None | type(Ellipsis)":
        try:
            return pending.poll(self._ser)
        except PORT_ERRORS as e:
            raise port_gone(self.port_name, e) from None

    def _record(self, values: Mapping[int, int], command: str) -> None:
        if self.trace:
            for ch, v in values.items():
                self.trace.record(ch, command, v)

    # ---- sync of the reply stream -----------------------------------------------------------
    # A reply given up may still come: a starved simulator, a USB-serial adapter's latency timer,
    # a hub's hiccup. Flushing once is not enough (its bytes may land after the flush, in the next
    # query's window), and nothing in the bytes says which query they answer. So after a reply
    # went missing, or bytes came that nobody asked for, or a reply could not be the one asked,
    # the driver no longer trusts the stream: it sends no query until the line has been quiet for
    # `_quiet_s` (bytes arriving meanwhile are counted and flushed, and the wait starts again),
    # and it does not pass on the positions of the first reply after that (a reply even later
    # than the quiet window would be in it). What is read is checked all the same: the subclass's
    # `_decode` rejects words that cannot be its reply, `_check_positions` readings that cannot be
    # pulses, and a reset, which ends the run, is asked again on a quiet line before it is called.
    def _reply_window(self, request: bytes, n: int) -> float:
        """How long the reply to `request` (`n` bytes) may take; the quiet window is twice the longest."""
        window = self._reply_timeout_s + (len(request) + n) * self._byte_s
        self._quiet_s = max(self._quiet_s, 2 * window)
        return window

    def _lose_sync(self) -> None:
        self._flush_input()
        self._resync_from = time.monotonic()
        self._untrusted_next = True

    def _desync(self, stale_bytes: int = 0) -> None:
        """A reply that was not the answer to its query: count it and start over on a quiet line."""
        self.counters["desynced_replies"] += 1
        self.counters["stale_bytes"] += stale_bytes
        self._lose_sync()

    def _line_quiet(self) -> bool:
        """Whether a query may be sent now: no byte waiting that no query asked for, and after a
        loss of sync none for `_quiet_s`. Does not block."""
        stale = self._waiting()
        if stale:
            self.counters["stale_bytes"] += stale
            self._lose_sync()
            return False
        if self._resync_from is not None:
            if time.monotonic() - self._resync_from < self._quiet_s:
                return False
            self._resync_from = None
        return True

    def _await_quiet(self) -> None:
        """`_line_quiet`, blocking (setup and shutdown queries), for at most QUIET_TRIES windows."""
        give_up = time.monotonic() + QUIET_TRIES * self._quiet_s
        while not self._line_quiet() and time.monotonic() < give_up:
            time.sleep(min(self._quiet_s / 4, 0.005))
        self._resync_from = None

    def _drain_pending(self) -> None:
        """Let the reply of a telemetry query in flight arrive (or time out) and drop it, so that
        it cannot be taken for the reply of the next query (an SSC-32 `Q` read `QP`'s bytes)."""
        pending, self._pending = self._pending, None
        while pending is not None and self._poll(pending) is ...:
            time.sleep(self._byte_s)
        if pending is not None and len(pending.buffer) < pending.n:
            self._lose_sync()         # the rest of it may still come

    def _query(self, request: bytes, n: int) -> bytes | None:
        """Send `request` and wait for its `n`-byte reply (None when it does not come in time)."""
        self._drain_pending()         # a blocking query supersedes any telemetry in flight
        self._await_quiet()
        self._flush_input()
        self._send(request)
        try:
            self._ser.timeout = self._reply_window(request, n)
            reply = self._ser.read(n)
        except PORT_ERRORS as e:
            raise port_gone(self.port_name, e) from None
        if len(reply) == n:
            return reply
        self._lose_sync()
        return None

    # ---- Bus interface ----------------------------------------------------------------------
    def _alive(self) -> bool:
        """One query that any working controller answers."""
        raise NotImplementedError

    def _position_query(self, ids: list[int]) -> tuple[bytes, int]:
        """(request, reply length) asking the pulse of every channel in `ids`."""
        raise NotImplementedError

    def _positions(self, ids: list[int], reply: bytes) -> dict[int, int]:
        """The pulses in a complete reply to `_position_query(ids)`."""
        raise NotImplementedError

    def read_positions(self, ids: Iterable[int]) -> dict[int, int | None]:
        ids = list(ids)
        request, n = self._position_query(ids)
        for _ in range(2):            # a second try, on a quiet line, after a desynchronised reply
            reply = self._query(request, n)
            if reply is None:
                self.counters["missing_replies"] += 1
                return {i: None for i in ids}
            positions = self._positions(ids, reply)
            if all(self._is_pulse(p) for p in positions.values()):
                return positions
            self._desync()
        return {i: None for i in ids}

    def ping(self, ids: Iterable[int]) -> dict[int, int | None]:
        # The controller answers for every channel, or for none; one lost reply is not silence
        # (the shutdown asks this before bringing the servos to neutral).
        alive = any(self._alive() for _ in range(PING_TRIES))
        return {i: (0 if alive else None) for i in ids}

    def close(self) -> None:
        try:
            if self._ser is not None:
                self._ser.close()
                self._ser = None
                if self.trace:
                    self.trace.close()
        finally:
            self.run_closers()   # e.g. stop the simulator, whatever happened above

    def recover(self) -> None:
        if self._ser is None:
            self._pending = None
            return
        try:
            self._drain_pending()
            self._ser.reset_input_buffer()
        except (BusFault, *PORT_ERRORS):
            self._pending = None  # the port is gone: the shutdown finds out who still answers

    def prepare_streaming(self, ids: Iterable[int], rate_hz: float) -> None:
        self._ids = list(ids)
        self._rate_hz = float(rate_hz)

    def telemetry_stats(self) -> dict[str, int]:
        return dict(self.counters)

    # ---- telemetry --------------------------------------------------------------------------
    def _telemetry_query(self) -> tuple[bytes, int, object]:
        """(request, reply length, tag) of the next telemetry query (`self._count` is its number)."""
        raise NotImplementedError

    def _decode(self, tag: object, reply: bytes) -> dict[int, int] | None:
        """Positions from a complete reply (None for a health query); raise BusFault on an error,
        StreamDesync for bytes that cannot be a reply to that query."""
        raise NotImplementedError

    def service(self, frame: int, budget_s: float = float("inf")) -> dict[int, int] | None:
        """Telemetry without blocking: a query sent after frame k's write is collected at a later
        frame (transmit and receive are separate lines, so the next write need not wait)."""
        if not self._ids or self.telemetry_hz <= 0:
            return None
        positions = None
        if self._pending is not None:
            pending = self._pending
            reply = self._poll(pending)
            if reply is ...:
                return None                      # still on its way: no new query meanwhile
            self._pending = None
            positions = self._check_reply(pending, reply)
        every = max(1, round(self._rate_hz / self.telemetry_hz))
        if frame % every and not self._silent:
            return positions
        if not self._line_quiet():
            return positions                     # this slot is skipped: the line is not to be trusted yet
        self._count += 1
        self.counters["telemetry_reads"] += 1
        request, n, tag = self._telemetry_query()
        self._flush_input()
        self._send(request)
        self._pending = PendingReply(n, self._reply_window(request, n), tag, trusted=not self._untrusted_next)
        self._untrusted_next = False
        return positions

    def _check_reply(self, pending: PendingReply, reply: bytes | None) -> dict[int, int] | None:
        """A collected telemetry reply: positions to pass on, None, or a BusFault."""
        if reply is None:
            self.counters["missing_replies"] += 1
            self._lose_sync()                    # what is still on its way is not the next reply
            if pending.buffer:
                # Part of it came (one query asks every channel, and each channel's answer is its
                # own reply packet): the controller is alive, some answers were lost.
                self._silent = 0
                return None
            self._silent += 1
            if self._silent >= self.silent_limit:
                raise BusFault(f"bus {self.port_name}: the {self.controller} stopped answering "
                               f"({self._silent} reads without a reply)", None, "silent",
                               answering=False)
            return None
        self._silent = 0
        extra = self._waiting()
        if extra:
            self._desync(extra)                  # more bytes than asked for: these were not all ours
            return None
        try:
            positions = self._decode(pending.tag, reply)
            if positions is not None:
                self._check_positions(positions)
        except StreamDesync:
            self._desync()
            return None
        if positions is None or not pending.trusted:
            return None
        self._record(positions, "present")
        return positions

    def _is_pulse(self, value: int) -> bool:
        return value == 0 or self.pulse_range[0] <= value <= self.pulse_range[1]

    def _check_positions(self, positions: Mapping[int, int]) -> None:
        """Raise StreamDesync for readings that are no pulses, BusFault for a confirmed reset.

        A reset (or power loss) restarts the board with every output off (the Maestro's default
        start-up setting, the SSC-32's only one): every channel that had a goal then reads 0. Some
        of them 0 and the others pulsing is a misread stream (a late Get Errors 0x0000 read as the
        first channel's pulse), and so is a value the board cannot generate."""
        if not all(self._is_pulse(p) for p in positions.values()):
            raise StreamDesync
        driven = [ch for ch in positions if self._last_goal.get(ch)]
        stopped = [ch for ch in driven if positions[ch] == 0]
        if not stopped:
            return
        if len(stopped) < len(driven):
            raise StreamDesync
        # It ends the run: ask again, on a quiet line, before saying so (a single channel's late
        # 0x0000 would otherwise pass for it). This blocks, only here. Only a pulse read back
        # refutes the reset: a controller that does not answer (a starved simulator, or one that
        # is still rebooting) leaves the reading as it was.
        self._lose_sync()
        for _ in range(PING_TRIES):
            again = self.read_positions(stopped)
            if any(again[ch] for ch in stopped):
                raise StreamDesync
            if all(again[ch] == 0 for ch in stopped):
                break
        raise BusFault(f"{self.who(stopped[0])}: pulses stopped (controller reset or power loss)",
                       stopped[0], "reset")
