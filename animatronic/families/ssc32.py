"""Lynxmotion SSC-32 / SSC-32U: hobby servos, positions in µs.

Each frame is a group move with T = the frame period: a linear ramp from the last pulse to the
new one over one period, which its pulses sample as they go: exactly one frame late.
"""

from __future__ import annotations

from animatronic.families import hobby
from animatronic.families.record import Family, IdRange

SCALE = 1
MODELS = hobby.models("ssc32", SCALE)

FAMILY = Family(
    name="ssc32",
    title="SSC-32",
    unit="µs",
    driver="animatronic.bus.ssc32:SSC32Bus",
    firmware="firmware_sim.ssc32:Ssc32Sim",
    ids=IdRange(0, 31, label="channel number", word="channel", sim_word="channel"),
    default_baud=9600,     # the SSC-32U's factory setting
    bauds=(2400, 9600, 38400, 115200),
    bus_keys=(),
    neutral_speed=lambda bus: 500.0,       # 500 µs/s, ~45 deg/s on a 180 deg servo
    silence_hint=hobby.silence_hint,
    hold_frames=1.0,
    pulse_wait_s=0.0 * hobby.PULSE_PERIOD_S,
    models=MODELS,
    dynamics=hobby.dynamics(MODELS, SCALE),
    sim_baud=115_200,
    sim_model=lambda protocol: "hobby",
    doc=__doc__ or "",
)
