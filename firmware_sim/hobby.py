"""A hobby (PWM) servo behind a Maestro or SSC-32 channel: the controller's pulse, and the horn.

Two things move. The controller ramps its output pulse towards the target (Maestro speed and
acceleration; SSC-32 timed group moves); that pulse is what Get Position / QP report, because a
hobby servo sends nothing back. The horn then follows the pulse as fast as the servo's motor goes,
with a deadband of a few microseconds (5-10 us, docs/hardware.md), and goes limp when the pulses stop. The
channel's `pulse_at(t)` supplies the pulse; this class integrates the horn behind it in steps of
at most `FOLLOW_STEP_S`.

Models: `hobby` (0.12 s/60 degrees, 5 us deadband), `hobby-fast` (0.06 s/60 degrees, 2 us), SG90,
MG90S and MG996R, with 1000 us of pulse = 90 degrees. `maestro-channel` and `ssc32-channel` are aliases of `hobby`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

from animatronic.errors import ConfigError
from firmware_sim.physics import Motion
from firmware_sim.servo import SimContext, SimServo, SimServoSpec

FOLLOW_STEP_S = 0.005
US_PER_DEGREE = 1000.0 / 90.0
HOBBY_MODELS: dict[str, tuple[float, float]] = {
    # model: (seconds per 60 degrees, deadband in microseconds)
    "hobby": (0.12, 5.0),
    "hobby-fast": (0.06, 2.0),
    # Named servos, speeds at 4.8 V and dead bands from their datasheets (calib/models.py agrees).
    "SG90": (0.10, 10.0),
    "MG90S": (0.10, 5.0),
    "MG996R": (0.17, 5.0),
}
ALIASES = {"maestro-channel": "hobby", "ssc32-channel": "hobby"}


class PulseSource(Protocol):
    """What a controller channel (Maestro or SSC-32) offers the servo plugged into it."""

    def pulse_at(self, t: float) -> float | None:
        """The output pulse at time t in device units, None while pulses are off."""

    def ramping(self, t: float) -> bool:
        """True while the pulse is still changing at time t."""

    def target(self) -> int:
        """The commanded target (0: off)."""


def canonical_model(model: str) -> str | None:
    model = ALIASES.get(model, model)
    return model if model in HOBBY_MODELS else None


def check_models(specs: Sequence[SimServoSpec], also_known: str = "") -> None:
    """Refuse a spec whose model is no hobby servo this simulator knows (`also_known`: the names a
    board's own aliases add to the list the error gives)."""
    for spec in specs:
        if canonical_model(spec.model) is None:
            raise ConfigError(f"channel {spec.id}: unknown hobby servo model '{spec.model}' "
                              f"(known: {', '.join(HOBBY_MODELS)}{also_known})")


class HobbyServo(SimServo):
    """A PWM servo: the horn follows its channel's pulse at the model's speed, limp while pulses are off."""

    def __init__(self, ctx: SimContext, spec: SimServoSpec, channel: PulseSource, units_per_us: float) -> None:
        model = canonical_model(spec.model)
        if model is None:
            raise KeyError(spec.model)
        s_per_60, deadband_us = HOBBY_MODELS[model]
        speed = 60.0 * US_PER_DEGREE / s_per_60 * units_per_us
        start = 1500 * units_per_us if spec.position is None else spec.position
        motion = Motion(start, v_max=speed, a_max=speed * 40.0, deadband=deadband_us * units_per_us,
                        hard_stops=spec.hard_stops)
        super().__init__(ctx, spec, motion)
        self.model = model
        self.channel = channel
        self.units_per_us = units_per_us

    def advance(self, t: float) -> None:
        m = self.motion
        while m.t < t:
            if not self.channel.ramping(m.t):
                m.drive(self.channel.pulse_at(t))
                m.advance(t)
                return
            step_end = min(t, m.t + FOLLOW_STEP_S)
            m.drive(self.channel.pulse_at(step_end))
            m.advance(step_end)

    def _goal(self) -> int | None:
        target = self.channel.target()
        return target or None

    def _torque(self) -> bool:
        return self.channel.pulse_at(self.ctx.now()) is not None

    def reset(self) -> None:
        """Power cycle of the servo alone changes nothing the controller holds."""
