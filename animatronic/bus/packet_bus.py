"""What every bus of addressed servos that answer reads shares, whatever its packet protocol.

Dynamixel is one (`animatronic.bus.dynamixel`); another protocol of the kind (Feetech STS/SCS:
ids, status packets, a position to read back) subclasses `PacketBus` the same way. Owned here:

- the telemetry schedule: a read every `rate_hz / telemetry_hz` frames, skipped when the frame's
  budget has no time for it, but at least every `MAX_TELEMETRY_GAP_S`, and every frame while a
  servo is suspect (a read went unanswered);
- silence: a servo is declared gone (`BusFault` "stopped answering") after `silent_limit`
  unanswered reads spanning at least `SILENT_MIN_S` from the first of them;
- held goals: servos found holding somewhere other than the last goal sent (see
  `StreamingBus.held_goals`);
- the counters of ridden-out trouble (`telemetry_stats`).

A subclass says how its protocol reads: `read_estimate_s` (the time one read of every servo
takes), `collect_telemetry` (the replies of a read in flight, checked) and `request_telemetry`
(start the next read, or make it now), and counts each reply with `answered` / `missed`.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping

from animatronic.bus.base import BusFault, StreamingBus

#: Longest time without telemetry (fault detection) even when the bus never has time for it.
MAX_TELEMETRY_GAP_S = 0.5
#: A servo is declared gone after `silent_limit` missed reads spanning at least this long, from
#: the first of them (longer than a reboot: a servo that resets is caught by its torque being off
#: instead; and longer than a USB hiccup or a scheduler stall, which are not an unplugged servo).
SILENT_MIN_S = 0.25
#: Setup transactions (ping, writes with a status reply) are retried: a lost reply is not a fault.
RETRIES = 5


class PacketBus(StreamingBus):
    """The protocol-independent half of a packet servo bus's driver (see the module docstring)."""

    has_feedback = True
    can_release = True

    def __init__(self, names: Mapping[int, str] | None, *, telemetry_hz: float, silent_limit: int) -> None:
        self.names = dict(names or {})
        self.telemetry_hz = float(telemetry_hz)
        self.silent_limit = int(silent_limit)
        #: The servos being streamed to (set by `start_streaming`), and the frame rate.
        self.streaming_ids: list[int] = []
        self.rate_hz = 100.0
        #: Telemetry reads made so far (a subclass may ask different items on different reads).
        self.telemetry_count = 0
        self.counters: dict[str, int] = {"telemetry_reads": 0, "missing_replies": 0, "corrupt_replies": 0}
        self._silent: dict[int, int] = {}        # consecutive telemetry reads without a reply
        self._first_miss: dict[int, float] = {}   # when each silent servo's silence was noticed
        self._last_read = time.monotonic()
        self._held: dict[int, int] = {}          # where re-armed servos hold (see held_goals)

    # ---- what a protocol supplies --------------------------------------------------------------
    def read_estimate_s(self, n: int, size: int) -> float:
        """Typical time of one read of `n` servos x `size` bytes."""
        raise NotImplementedError

    #: Bytes of the item a telemetry read asks (for `read_estimate_s`): the present position's.
    telemetry_size: int = 4

    def collect_telemetry(self) -> dict[int, int] | None:
        """The replies of a telemetry read still in flight, checked: positions if it read them."""
        return None

    def request_telemetry(self) -> dict[int, int] | None:
        """Start this frame's telemetry read (its replies collected by `collect_telemetry`
        before the next frame), or make it now and return the positions it read."""
        raise NotImplementedError

    # ---- the shared logic ------------------------------------------------------------------------
    def start_streaming(self, ids: Iterable[int], rate_hz: float) -> None:
        """Streaming to `ids` at `rate_hz` begins (from `prepare_streaming`): no silence yet."""
        self.streaming_ids = list(ids)
        self.rate_hz = float(rate_hz)
        self._silent = {i: 0 for i in self.streaming_ids}
        self._first_miss = {}

    def service(self, frame: int, budget_s: float = float("inf")) -> dict[int, int] | None:
        """Telemetry without blocking the frame: the read in flight is collected and checked, and
        a new one requested when it is due and the frame's `budget_s` leaves time for it."""
        if not self.streaming_ids or self.telemetry_hz <= 0:
            return None
        positions = self.collect_telemetry()
        if not self.telemetry_due(frame, budget_s):
            return positions
        read = self.request_telemetry()
        return positions if read is None else read

    def telemetry_due(self, frame: int, budget_s: float) -> bool:
        """Whether frame `frame` makes a telemetry read (and if so, counts it)."""
        every = max(1, round(self.rate_hz / self.telemetry_hz))
        suspect = any(self._silent.values())
        if frame % every and not suspect:
            return False
        overdue = time.monotonic() - self._last_read > MAX_TELEMETRY_GAP_S
        if (self.read_estimate_s(len(self.streaming_ids), self.telemetry_size) > budget_s
                and not suspect and not overdue):
            return False  # the bus has no time this frame; telemetry waits for the next slot
        # (When it never has time, e.g. a 16 ms USB latency timer at 100 Hz, a read is forced
        # every MAX_TELEMETRY_GAP_S: a late frame now and then beats a dead servo unnoticed.)
        self._last_read = time.monotonic()
        self.telemetry_count += 1
        return True

    def missed(self, servo_id: int) -> None:
        """`servo_id` did not answer a telemetry read: raises `BusFault` once it has been silent
        for `silent_limit` reads and `SILENT_MIN_S`."""
        self._silent[servo_id] += 1
        # Timed from the first missed read, not the last reply (up to a telemetry period
        # earlier): a 50 ms stall right after a read is not 150 ms of silence.
        quiet_s = time.monotonic() - self._first_miss.setdefault(servo_id, time.monotonic())
        if self._silent[servo_id] >= self.silent_limit and quiet_s >= SILENT_MIN_S:
            raise BusFault(f"{self.who(servo_id)}: stopped answering "
                           f"({self._silent[servo_id]} telemetry reads without a reply)",
                           servo_id, "silent", answering=False)

    def answered(self, servo_id: int) -> None:
        """`servo_id` answered a telemetry read: its silence is over."""
        self._silent[servo_id] = 0
        self._first_miss.pop(servo_id, None)

    def hold_at(self, servo_id: int, position: int) -> None:
        """`servo_id` now holds `position`, not the last goal sent (reported by `held_goals`)."""
        self._held[servo_id] = position

    def held_goals(self) -> dict[int, int]:
        held, self._held = self._held, {}
        return held

    def telemetry_stats(self) -> dict[str, int]:
        return dict(self.counters)
