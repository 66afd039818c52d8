"""What every simulated servo offers the in-process API, whatever bus it hangs on.

`SimServoSpec` describes a servo to build; `SimServo` is the base of the Dynamixel servo and the
hobby servo behind a Maestro or SSC-32 channel. API reads (`present_position`, ...) first bring
the physics up to the present, under the simulator's lock, so they are what the device would
report at that instant.
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

from firmware_sim.physics import Motion

if TYPE_CHECKING:
    from collections.abc import Callable

    from animatronic.tracefile import TraceRecorder


@dataclass(frozen=True)
class SimServoSpec:
    """One simulated servo. For Maestro / SSC-32, `id` is the channel number.

    model: a Dynamixel model name (`XL330-M288-T`, `XL430-W250-T`, `XM430-W350-T`, `AX-12A`) or a
    hobby servo (`hobby`, `hobby-fast`; `maestro-channel` and `ssc32-channel` mean `hobby`).
    position: where the horn starts, in device units (None: the middle of the range).
    hard_stops: (lo, hi) mechanical stops in device units, or None.
    """

    id: int
    model: str = "XL330-M288-T"
    position: int | None = None
    hard_stops: tuple[int, int] | None = None


class SimContext:
    """What servos share with their simulator: clock, lock, trace."""

    def __init__(self, trace: "TraceRecorder", lock: threading.RLock | None = None) -> None:
        self.t0 = time.monotonic()
        self.lock = lock or threading.RLock()
        self.trace = trace
        self.wake: Callable[[], None] = lambda: None   # the serving loop re-plans its sleep

    def now(self) -> float:
        return time.monotonic() - self.t0


class SimServo:
    """Base class: physics, plug state and the API the tests and tools use."""

    units = "device units"

    def __init__(self, ctx: SimContext, spec: SimServoSpec, motion: Motion) -> None:
        self.ctx = ctx
        self.spec = spec
        self.motion = motion
        self.unplugged = False

    # -- overridden by the device classes -------------------------------------------------------
    @property
    def id(self) -> int:
        return self.spec.id

    def advance(self, t: float) -> None:
        self.motion.advance(t)

    def reported_position(self) -> int:
        """Present position as the device would report it (trace `present` rows)."""
        return round(self.motion.position)

    def _goal(self) -> int | None:
        raise NotImplementedError

    def _torque(self) -> bool:
        raise NotImplementedError

    def raise_hardware_error(self, kind: str) -> None:
        raise NotImplementedError(f"{type(self).__name__} has no hardware error reporting")

    def reset(self) -> None:
        """Power cycle (brown-out): everything volatile back to its power-on value."""
        raise NotImplementedError

    # -- API ------------------------------------------------------------------------------------
    def _sync(self) -> None:
        self.advance(self.ctx.now())

    @property
    def present_position(self) -> int:
        """The simulated physical position, in device units."""
        with self.ctx.lock:
            self._sync()
            return self.reported_position()

    @property
    def physical_position(self) -> float:
        with self.ctx.lock:
            self._sync()
            return self.motion.position

    @property
    def goal_position(self) -> int | None:
        with self.ctx.lock:
            return self._goal()

    @property
    def torque_enabled(self) -> bool:
        with self.ctx.lock:
            return self._torque()

    @property
    def moving(self) -> bool:
        with self.ctx.lock:
            self._sync()
            return self.motion.moving

    def push_by_hand(self, target_units: float, speed: float = 1000.0) -> None:
        """Move the horn by hand towards `target_units` at `speed` units/s; only moves while limp.

        Hard stops still apply. The push is forgotten if the servo is driven before it arrives.
        """
        with self.ctx.lock:
            self._sync()
            self.motion.push(target_units, speed)
        self.ctx.wake()

    def set_hard_stops(self, stops: tuple[float, float] | None) -> None:
        with self.ctx.lock:
            self._sync()
            if stops is not None and stops[0] > stops[1]:
                raise ValueError("hard stops must be (lo, hi) with lo <= hi")
            self.motion.hard_stops = None if stops is None else (float(stops[0]), float(stops[1]))
            self.motion.clamp()

    def unplug(self) -> None:
        """The cable comes out: no more replies, no more motion (the horn is limp)."""
        with self.ctx.lock:
            self._sync()
            self.unplugged = True
            self.motion.frozen = True
            self.motion.velocity = 0.0

    def replug(self) -> None:
        """The cable goes back in: the servo powers up again from scratch."""
        with self.ctx.lock:
            self._sync()
            self.unplugged = False
            self.motion.frozen = False
            self.reset()
