"""Hobby servos, shared by the families that drive them with pulses (Maestro, SSC-32, ...).

A hobby servo has no model number and no feedback; its position is a pulse width, so the same
model has a range of 2000..10000 on a Maestro (quarter-microseconds) and 500..2500 on an SSC-32
(microseconds): `models(kind, units_per_us)` builds the table in a controller's units.

Speeds are the sellers' "s/60°" at 4.8 V, taking the nominal 2000 µs of pulse = 180°.
"""

from __future__ import annotations

from animatronic.families.record import ServoDynamics, ServoModel

#: (name, seconds per 60 degrees at 4.8 V). `hobby` and `hobby-fast` are the generic models the
#: simulator (firmware_sim.hobby) knows.
SPEEDS = (("hobby", 0.12), ("hobby-fast", 0.06), ("SG90", 0.10), ("MG90S", 0.10), ("MG996R", 0.17))
PULSE_MIN_US, PULSE_MAX_US = 500, 2500
US_PER_60_DEG = 2000 / 3.0
#: Hobby servo pulses repeat every 20 ms (the Maestro's default period; analog servos expect 50 Hz).
PULSE_PERIOD_S = 0.020

#: Under load a servo is slower than its no-load datasheet speed: the lips' and jaw's springs and
#: the supply sagging under several stalled motors. 85 % is the usual derating for small geared
#: servos (and leaves the planner a margin); `calibrate` measures the real figure on Dynamixels.
LOAD_DERATING = 0.85
#: No datasheet gives an acceleration: hobby servos (light gear trains, bang-bang drive) reach
#: their speed in ~30 ms. An estimate on the slow side, so the plan stays followable.
RISE_S = 0.030
#: Response lag (s): the amplifier reacting to a new pulse width (the pulse itself reaches it at
#: the controller's pace, which the family's `hold_frames`/`pulse_wait_s` add). An estimate.
LAG_S = 0.003
#: Deadband: the datasheets' "dead band width" (SG90 10 µs, MG90S and MG996R 5 µs; the generic
#: `hobby` 5 µs, `hobby-fast` a digital servo's 2 µs).
DEADBAND_US = {"hobby": 5.0, "hobby-fast": 2.0, "SG90": 10.0, "MG90S": 5.0, "MG996R": 5.0}


def model(name: str, s_per_60: float, kind: str, scale: int) -> ServoModel:
    """One hobby model on a controller counting `scale` units per microsecond."""
    speed_us = US_PER_60_DEG / s_per_60
    return ServoModel(name, kind, (), 0, PULSE_MIN_US * scale, PULSE_MAX_US * scale, speed_us * scale,
                      jog_fine=5 * scale, jog_coarse=50 * scale, margin=10 * scale,
                      # A controller reports only the pulse it is sending: no feedback.
                      has_feedback=False)


def models(kind: str, scale: int) -> tuple[ServoModel, ...]:
    return tuple(model(name, s, kind, scale) for name, s in SPEEDS)


def dynamics(table: tuple[ServoModel, ...], scale: int) -> dict[str, ServoDynamics]:
    """The datasheet dynamics of hobby models in a controller's units."""
    out = {}
    for m in table:
        speed = m.no_load_speed * LOAD_DERATING
        out[m.name] = ServoDynamics(speed=speed, accel=speed / RISE_S, lag_s=LAG_S,
                                    deadband=DEADBAND_US[m.name] * scale)
    return out


def silence_hint(bus: object) -> str:
    """Why no channel answers on a controller: the line rate tried."""
    return f"; tried {bus.baud} baud: a controller set to a different baud (bus.baud) does not answer"  # type: ignore[attr-defined]
