"""How a simulated servo horn moves: speed and acceleration limits, deadband, hard stops, hands.

One `Motion` per servo, in the device's own position units. While driven (torque on, or pulses on
for a hobby servo) the horn chases its goal with a velocity that is limited by the speed limit and
by the distance it can still stop in at the acceleration limit, which produces the trapezoidal
profile the Dynamixel firmware and the Maestro speed/acceleration settings produce, and keeps doing
the right thing when the goal changes mid-move. Inside the deadband the controller leaves the horn
alone. While limp, the horn only moves when pushed by hand. Hard stops are mechanical: nothing
passes them, whatever the drive or the hand.

Integration is lazy: `advance(t)` steps from the last time in steps of at most `MAX_STEP_S`, and
costs nothing while the horn is at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

MAX_STEP_S = 0.001


@dataclass
class HandPush:
    """A hand moving a limp horn towards `target`."""
    target: float
    speed: float          # units per second


class Motion:
    """The physical state of one horn."""

    def __init__(self, position: float, *, v_max: float, a_max: float, deadband: float,
                 hard_stops: tuple[float, float] | None = None, t0: float = 0.0) -> None:
        self.position = float(position)
        self.velocity = 0.0
        self.v_max = float(v_max)
        self.a_max = float(a_max)
        self.deadband = float(deadband)
        self.hard_stops = hard_stops
        self.goal: float | None = None   # None: limp
        self.hand: HandPush | None = None
        self.frozen = False              # unplugged: no power, nothing moves it but a hand
        self.stalled = False             # pressed against a hard stop by its own drive
        self.t = t0
        self.clamp()

    # -- commands -------------------------------------------------------------------------------
    def drive(self, goal: float | None) -> None:
        """Hold / move to `goal`; None lets the horn go limp."""
        self.goal = None if goal is None else float(goal)
        self.stalled = False
        if goal is None:
            self.velocity = 0.0

    def push(self, target: float, speed: float) -> None:
        """A hand moves the horn towards `target` at `speed` units/s (only felt while limp)."""
        if not (speed > 0 and math.isfinite(speed) and math.isfinite(target)):
            raise ValueError(f"push to {target} at {speed} units/s: need a finite target and a finite speed > 0")
        self.hand = HandPush(float(target), float(speed))

    @property
    def moving(self) -> bool:
        return self.velocity != 0.0 or (self.goal is not None and not self.frozen and not self.stalled
                                        and abs(self.goal - self.position) > self.deadband)

    # -- integration ----------------------------------------------------------------------------
    def advance(self, t: float) -> None:
        dt_total = t - self.t
        if dt_total <= 0:
            return
        if self._at_rest():
            self.t = t
            return
        steps = max(1, math.ceil(dt_total / MAX_STEP_S))
        dt = dt_total / steps
        for _ in range(steps):
            self._step(dt)
            if self._at_rest():
                break
        self.t = t

    def _at_rest(self) -> bool:
        if self.velocity != 0.0:
            return False
        if self.goal is None or self.frozen:
            return self.hand is None
        if self.stalled:
            return True
        return abs(self.goal - self.position) <= self.deadband

    def _step(self, dt: float) -> None:
        if self.goal is None or self.frozen:
            self.velocity = 0.0
            if self.hand is not None:
                error = self.hand.target - self.position
                move = math.copysign(min(abs(error), self.hand.speed * dt), error)
                self.position += move
                if abs(error) <= self.hand.speed * dt or self.clamp():
                    self.hand = None
                self.clamp()
            return
        self.hand = None  # a driven servo resists the hand (it holds its goal)
        error = self.goal - self.position
        if abs(error) <= self.deadband and abs(self.velocity) <= self.a_max * dt:
            self.velocity = 0.0
            return
        # The fastest speed from which the horn can still stop at the goal, for this step size:
        # v*dt plus the braking distance from (v - a*dt) must not exceed the error.
        a_dt = self.a_max * dt
        v_stop = -a_dt / 2 + math.sqrt(a_dt * a_dt / 4 + 2.0 * self.a_max * abs(error))
        v_wanted = math.copysign(min(self.v_max, v_stop), error)
        dv = max(-self.a_max * dt, min(self.a_max * dt, v_wanted - self.velocity))
        self.velocity += dv
        new_position = self.position + self.velocity * dt
        if (self.goal - new_position) * error <= 0:   # would pass the goal: arrive
            new_position = self.goal
            self.velocity = 0.0
        self.position = new_position
        if self.clamp():
            self.velocity = 0.0  # stalled against a hard stop until the goal changes
            self.stalled = True

    def clamp(self) -> bool:
        """Keep the horn inside its hard stops; True if it is touching one."""
        if self.hard_stops is None:
            return False
        lo, hi = self.hard_stops
        if self.position < lo:
            self.position = lo
            return True
        if self.position > hi:
            self.position = hi
            return True
        return False
