"""Pololu Maestro (Micro 6 / Mini 12, 18, 24 channels): hobby servos, positions in quarter-µs.

Streamed with speed 0 (as the driver sets it), a target jumps and is held for the frame (half a
frame late, like a Dynamixel) and goes out with the channel's next pulse, one every 20 ms: half
of one on average.
"""

from __future__ import annotations

from animatronic.families import hobby
from animatronic.families.record import Family, IdRange

SCALE = 4                 # quarter-microseconds per microsecond
MODELS = hobby.models("maestro", SCALE)

FAMILY = Family(
    name="maestro",
    title="Maestro",
    unit="quarter-µs",
    driver="animatronic.bus.maestro:MaestroBus",
    firmware="firmware_sim.maestro:MaestroSim",
    ids=IdRange(0, 23, label="channel number", word="channel", sim_word="channel"),   # Mini Maestro 24
    default_baud=115200,
    bauds=None,           # any rate: the USB command port ignores it, the TTL port auto-detects
    bus_keys=(),
    neutral_speed=lambda bus: 2000.0,      # 500 µs/s, ~45 deg/s on a 180 deg servo
    silence_hint=hobby.silence_hint,
    hold_frames=0.5,
    pulse_wait_s=0.5 * hobby.PULSE_PERIOD_S,
    models=MODELS,
    dynamics=hobby.dynamics(MODELS, SCALE),
    sim_baud=115_200,
    sim_model=lambda protocol: "hobby",
    doc=__doc__ or "",
)
