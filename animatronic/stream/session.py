"""The streaming session: open the bus, approach neutral, then send the shaped goals, frame by frame.

    with RobotSession(robot, cal, port="sim", opener=open_robot_bus) as session:  # at neutral
        result = session.stream(motion, wav=...)     # a ShapedMotion, in time with the audio
    # leaving the block: neutral, hold or release, bus closed, simulator stopped

Frame k is sent at `t0 + k / rate` (t0: the audio's first sample, marked in the trace as
`voice_start`) and carries `motion.goals[k]` (animatronic.shaping: already
lag-advanced per servo), through `SafetyStage` (limits, then speed), always last, in
`send_frames`: the one frame loop, which the head's runner (head/runner.py) runs too. A plan to
stream as it is becomes a motion by `unshaped(traj, cal, robot)`: the calibrated plan at
`k / rate + lead_s`. Any `BusFault` (and
Ctrl-C, SIGTERM, SIGHUP) while the session is open
ends in `safe_shutdown` before the exception leaves the `with` block; the fault's message names the
servo, and the CLI prints it as the `error: ` line (exit 1; 130 for Ctrl-C, 143 for SIGTERM, 129
for SIGHUP).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from animatronic.bus import open_bus, silence_hint
from animatronic.bus.base import BusFault, StreamingBus
from animatronic.errors import BusError
from animatronic.shaping import ShapedMotion
from animatronic.shaping.stage import frame_times
from animatronic.signals import deferred
from animatronic.stream.audio import AudioPlayer
from animatronic.stream.safety import Pose, SafetyStage, approach, safe_shutdown, settle
from animatronic.stream.scheduler import StatusLine, StreamStats, run_frames
from animatronic.trajectory import Trajectory

if TYPE_CHECKING:
    from calib.robot import Robot
    from calib.transmission import Calibration

#: How long a servo may stay silent at first contact before the session refuses to start.
FIRST_CONTACT_S = 0.5


def unshaped(traj: Trajectory, cal: "Calibration", robot: "Robot") -> ShapedMotion:
    """The calibrated plan as it is, as a motion to stream: frame k carries the plan at
    k / rate + lead_s (frame_targets), with no servo-aware shaping (what a test or benchmark of
    the stream itself sends; `--shaping off` also limits the goals to the servos' dynamics)."""
    rate = float(robot.rate_hz)
    times, goals = frame_targets(traj, cal.to_device, rate, robot.lead_s)
    units = goals.astype(float)
    return ShapedMotion(rate, times, goals, units, units, tuple(cal.servo_names),
                        channels=tuple(cal.channels), cal=cal, shaped=False)


def send_frames(session: "RobotSession", goals: np.ndarray, t0: float, stats: StreamStats, *,
                before: Callable[[], None] | None = None,
                sent: Callable[[int, np.ndarray], None] | None = None,
                status: StatusLine | None = None) -> None:
    """The one frame loop every stream runs (an utterance, the head's, the way to rest): frame k
    at `t0 + k / rate` is `goals[k]` through the session's SafetyStage (limits, then speed, from
    the last goal sent: always last), sent, then the driver's between-frame service (telemetry,
    fault checks) within what is left of the period. `before()` runs first each frame (it may raise
    to stop the loop: a cut utterance); `sent(k, goal)` after each send."""
    bus, pose, stage = session.bus, session.pose, session.stage
    assert bus is not None and pose is not None, "frames outside the session"

    def frame(k: int, budget: float) -> None:
        if before is not None:
            before()
        goal = stage.apply(goals[k], pose.goal)
        pose.send(bus, goal)
        if sent is not None:
            sent(k, goal)
        pose.service(bus, k, budget)

    run_frames(len(goals), session.rate_hz, frame, t0=t0, status=status, stats=stats)


def frame_targets(traj: Trajectory, to_device: Callable[[np.ndarray], np.ndarray], rate_hz: float,
                  lead_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(frame times, device goals[frames, servos]) of the unshaped plan: frame k carries the plan
    at k/rate + lead.

    One frame per plan frame at the stream rate: frames 0..round(duration * rate). The plan is
    sampled by linear interpolation and held at its ends (Trajectory.sample). An empty plan gives
    no frames (the session then only goes to neutral and back).
    """
    times = frame_times(traj, rate_hz)
    if len(times) == 0:
        return times, np.asarray(to_device(np.zeros((0, len(traj.channels)))), dtype=np.int64)
    return times, np.asarray(to_device(traj.sample(times + lead_s)), dtype=np.int64)


@dataclass
class StreamResult:
    stats: StreamStats
    telemetry: dict[str, int] = field(default_factory=dict)
    first_frame_at: float | None = None     # monotonic time the first frame was sent
    audio: str = ""
    goals: list[np.ndarray] = field(default_factory=list, repr=False)   # per frame sent
    targets: np.ndarray | None = field(default=None, repr=False)       # calibrated plan at t + lead
    writes_before: int = 0      # goal frames written before the stream (start, approach)


class RobotSession:
    """One connected robot. `cal` is any object with ids, neutral, lo, hi (calib.Calibration)."""

    def __init__(self, robot: "Robot", cal: "Calibration", port: str | None = None, trace_path: str | None = None,
                 sim_faults: str | None = None, sim_start: Mapping[int, int] | None = None,
                 log: Callable[[str], object] = sys.stderr.write,
                 opener: Callable[..., StreamingBus] = open_bus) -> None:
        self.robot = robot
        # `open_bus` for a device path; the command layer passes its opener that also starts the
        # simulator for port "sim" (animatronic.simbus), which this layer never imports.
        self.opener = opener
        self.cal = cal
        self.bus_config = robot.bus if port is None else dataclasses.replace(robot.bus, port=port, port_from="--port")
        self.trace_path = trace_path
        self.sim_faults = sim_faults
        self.sim_start = sim_start
        self.log = log
        self.rate_hz = float(robot.rate_hz)
        self.ids = list(cal.ids)
        self.neutral = np.asarray(cal.neutral, dtype=np.int64)
        speeds = [robot.servos[n].max_speed for n in cal.servo_names]
        self.stage = SafetyStage(cal.lo, cal.hi, speeds, self.rate_hz)
        #: {id: (lo, hi)}: the stage's limits, given to the driver (`StreamingBus.keep_within`)
        self.bus_limits = {i: (int(lo), int(hi)) for i, lo, hi in zip(self.ids, cal.lo, cal.hi)}
        self.bus: StreamingBus | None = None
        self.sim = None             # the simulator behind --port sim (kept for inspection)
        self.pose: Pose | None = None
        self.shutdown_notes: list[str] = []

    # ---- context -------------------------------------------------------------------------
    def __enter__(self) -> "RobotSession":
        try:
            self.open()
        except BaseException as e:
            self.__exit__(type(e), e, e.__traceback__)
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        fault = exc if isinstance(exc, BusFault) else None
        # Ctrl-C, SIGTERM or SIGHUP during the shutdown or while the port closes (which writes
        # the trace) waits until both are done (animatronic.signals).
        with deferred():
            try:
                if self.bus is not None and self.pose is not None:
                    self.shutdown_notes = safe_shutdown(
                        self.bus, self.pose, self.neutral, self.stage, self.rate_hz,
                        self.robot.neutral_speed, self.robot.on_exit, fault, self.log)
            finally:
                self.close()

    def close(self) -> None:
        if self.bus is not None:
            bus, self.bus = self.bus, None
            bus.close()

    # ---- start: connect, read where the servos are, go to neutral gently ------------------
    def open(self) -> None:
        self.bus = self.opener(self.bus_config, self.robot.servos, self.sim_faults, self.trace_path,
                               rate_hz=self.rate_hz, sim_start=self.sim_start)
        bus = self.bus
        self.sim = getattr(bus, "sim", None)
        # The limits the safety stage keeps every goal inside, for a device that rounds goals
        # onto a grid of its own (not in the opener: calibrate jogs past the file's limits).
        bus.keep_within(self.bus_limits)
        found = bus.ping(self.ids)
        silent = [i for i in self.ids if found.get(i) is None]
        # First contact: a bus that is still waking up (servos booting after power-on, a USB
        # adapter settling, the simulator's thread not yet scheduled on a loaded machine) gets a
        # moment longer before a servo is declared missing.
        patience = time.monotonic() + FIRST_CONTACT_S
        while silent and time.monotonic() < patience:
            again = bus.ping(silent)
            silent = [i for i in silent if again.get(i) is None]
        if silent:
            raise BusError(f"{bus.who(silent[0])} does not answer on {self.bus_config.port}"
                           + (f" (nor {len(silent) - 1} more)" if len(silent) > 1 else "")
                           + (silence_hint(self.bus_config) if len(silent) == len(self.ids) else ""))
        # From torque off until the session knows a pose to bring the servos back from, a stop
        # signal waits (a few transactions): cut short there, the servos would be left limp.
        with deferred():
            bus.prepare_streaming(self.ids, self.rate_hz)    # Dynamixel: torque off for EEPROM
            present = bus.read_positions(self.ids) if bus.has_feedback else {}
            known = {i: p for i, p in present.items() if bus.known_position(p)}
            if len(known) == len(self.ids):
                # Start from where each servo is (clamped: nothing outside the limits, ever),
                # with the device's own speed limit set first: a servo found outside its limits
                # moves to the nearest limit gently (a hobby board's pulses are on already).
                start = self.stage.clamp(np.array([known[i] for i in self.ids]))
                self.pose = Pose(self.ids, start)
                bus.set_speed(self.ids, self.robot.neutral_speed)
                self.pose.send(bus, start)
                bus.hold(self.ids)
            else:
                # The board does not know where the servos are (pulses off since power-up): the
                # first pulse moves each at its own speed, whatever we send. Let the controller
                # ramp to neutral at the neutral speed, then allow the streaming speed.
                self.pose = Pose(self.ids, self.neutral)
                bus.set_speed(self.ids, self.robot.neutral_speed)
                self.pose.send(bus, self.neutral)
        if len(known) == len(self.ids):
            approach(bus, self.pose, self.neutral, self.stage.with_speed(self.robot.neutral_speed),
                     self.rate_hz)
            if bus.ramps_on_device:
                # The board's own speed limit may have held its pulse behind our frames (an
                # SSC-32 group move waits for its slowest servo): lifting the limit now would let
                # the rest of the way go at full speed. Wait until the pulse is there.
                span = float(np.max(self.stage.hi - self.stage.lo))
                settle(bus, self.ids, self.neutral, tolerance=0, silent_ok=False,
                       timeout_s=min(3.0, span / self.robot.neutral_speed))
        else:
            span = float(np.max(self.stage.hi - self.stage.lo))
            settle(bus, self.ids, self.neutral, tolerance=25,
                   timeout_s=min(3.0, span / self.robot.neutral_speed))
            if bus.zero_is_unknown and not bus.ramps_on_device:
                # A pulse board without a speed limit (PCA9685): the servos are on their way at
                # their own speed, and what the board reports is the pulse, not the horn. Say
                # so, and give the slowest the time to cross its range before the stream starts.
                self.log("note: the board does not know where the servos are (no pulses since it "
                         "powered up): each moves to neutral at its own speed\n")
                time.sleep(min(3.0, max((s.limits[1] - s.limits[0]) / s.dynamics.speed + s.dynamics.lag_s
                                        for s in self.robot.servos.values())))
        bus.set_speed(self.ids, None)            # the software speed limit governs from now on

    # ---- the stream ------------------------------------------------------------------------
    def stream(self, motion: ShapedMotion, wav: str | None = None, audio: bool = True,
               status: bool | None = None, player: AudioPlayer | None = None) -> StreamResult:
        """Stream `motion` (its goals; `unshaped(traj, ...)` for a plan as it is) in time with
        `wav` (or with `player`, an AudioPlayer made earlier so the sound device was opening
        meanwhile; the player is stopped here either way)."""
        assert self.bus is not None and self.pose is not None, "stream() outside the session"
        bus, pose = self.bus, self.pose
        if motion.goals.shape[1:] != (len(self.ids),) or motion.rate_hz != self.rate_hz:
            raise ValueError(f"the motion has {motion.goals.shape[1:]} servos at {motion.rate_hz} Hz; "
                             f"the robot {len(self.ids)} at {self.rate_hz} Hz")
        targets = np.asarray(motion.goals, dtype=np.int64)
        if player is None:
            player = AudioPlayer(wav, enabled=audio)
        if player.wav is not None:
            self.log(player.message + "\n")
        result = StreamResult(StreamStats(self.rate_hz), audio=player.message)
        bus.begin_frames(self.ids)     # armed until safe_shutdown's end_frames

        result.targets = targets
        result.writes_before = pose.writes

        def sent(k: int, goal: np.ndarray) -> None:
            result.goals.append(goal)
            if result.first_frame_at is None:
                result.first_frame_at = time.monotonic()

        try:
            t0 = player.start()
            bus.mark_voice_start(t0)       # the trace's voice_start row: time zero of the timings
            send_frames(self, targets, t0, result.stats, sent=sent,
                        status=StatusLine(len(targets), self.rate_hz, status))
            player.wait(timeout=2.0)
        finally:
            player.stop()
            result.telemetry = bus.telemetry_stats()
        return result
