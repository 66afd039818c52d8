"""Feetech bus servos: the STS/SMS series (`protocol: sts`) and the SCS series (`protocol: scs`)
(docs/hardware.md, "Feetech bus servos").

Half-duplex serial packets much like Dynamixel Protocol 1.0, driven through the vendor SDK
(`feetech-servo-sdk`, as LeRobot does). One bus speaks one protocol: STS stores 16-bit values
little-endian and has SYNC_READ, SCS stores them big-endian and has none. Positions are steps:
4096 per revolution on STS (2048 = centred), 1024 over 300 degrees on SCS. The controller is the
servo itself: a goal is taken at once and held until the next frame, on average half a frame
late against the straight line through the goals.
"""

from __future__ import annotations

from typing import Any

from animatronic.families.hobby import LOAD_DERATING
from animatronic.families.record import BusKey, Family, IdRange, ServoDynamics, ServoModel

STS_STEPS = 4096
SCS_STEPS_PER_DEG = 1024 / 300


def _sts_speed(s_per_60: float) -> float:
    return STS_STEPS * 60 / s_per_60 / 360


# No-load speeds: the sellers' datasheet figures (STS3215 0.222 s/60 deg at 7.4 V, STS3032 0.09 s
# at 6 V, STS3250 0.133 s at 12 V, SCS0009 0.1 s at 6 V). Model numbers as a ping reads them
# (addresses 3-4 in the bus's byte order): STS3215 777, STS3250 2825, SCS0009 1284 (LeRobot's
# table); STS3032 521 from what Feetech's own tool shows (09 02), not yet read from a unit.
# Jog steps and margins: as on Dynamixel (the same resolution: 4096 a turn, 1024 over 300 deg).
MODELS = (
    ServoModel("STS3215", "feetech", ("sts",), 777, 0, 4095, _sts_speed(0.222), 4, 40, 20, True),
    ServoModel("STS3032", "feetech", ("sts",), 521, 0, 4095, _sts_speed(0.09), 4, 40, 20, True),
    ServoModel("STS3250", "feetech", ("sts",), 2825, 0, 4095, _sts_speed(0.133), 4, 40, 20, True),
    ServoModel("SCS0009", "feetech", ("scs",), 1284, 0, 1023, SCS_STEPS_PER_DEG * 60 / 0.1, 2, 20, 6, True),
)

#: No datasheet gives an acceleration: like a Dynamixel X, a small bus servo reaches its speed
#: ~50 ms from rest with no Acceleration ramp (motor time constant through the gearbox, the
#: linkage, the position loop). An estimate on the slow side.
RISE_S = 0.050
#: Response lag (s) from a goal reaching the servo to the horn following it: a position loop
#: slower than the X series' (STS), a potentiometer and a softer loop (SCS). Estimates;
#: `calibrate` measures them.
LAG_S = {"STS3215": 0.006, "STS3032": 0.006, "STS3250": 0.006, "SCS0009": 0.008}
#: Deadband: the STS magnetic encoder holds to about a step; SCS0009's potentiometer about one.
DEADBAND = {"STS3215": 1.0, "STS3032": 1.0, "STS3250": 1.0, "SCS0009": 1.0}


def _dynamics(m: ServoModel) -> ServoDynamics:
    speed = m.no_load_speed * LOAD_DERATING
    return ServoDynamics(speed=speed, accel=speed / RISE_S, lag_s=LAG_S[m.name], deadband=DEADBAND[m.name])


#: feetech-servo-sdk's PortHandler opens only these. The servos' own table (Baud_Rate index 0-7:
#: 1M, 500k, 250k, 128k, 115200, 76800, 57600, 38400) has 76800, which the SDK refuses.
BAUDS = (38400, 57600, 115200, 128000, 250000, 500000, 1000000)


def _protocol(value: Any) -> str:
    if value not in ("sts", "scs"):
        raise ValueError(f"must be sts (STS/SMS series) or scs (SCS series), not {value!r}")
    return str(value)


def _neutral_speed(bus: Any) -> float:
    # ~35 deg/s: 400 steps/s of 4096 per turn (STS), 120 steps/s of 1228.8 per turn (SCS).
    return 120.0 if bus.protocol == "scs" else 400.0


def _silence_hint(bus: Any) -> str:
    tried = (bus.protocol or "sts").upper()
    other = "SCS" if tried == "STS" else "STS"
    return (f"; tried Feetech {tried} at {bus.baud} baud: {other} servos (bus.protocol) or servos set "
            f"to a different baud (bus.baud; STS factory setting 1000000) do not answer")


FAMILY = Family(
    name="feetech",
    title="Feetech",
    unit="steps",
    driver="animatronic.bus.feetech:FeetechBus",
    firmware="firmware_sim.feetech:FeetechFirmware",
    ids=IdRange(0, 253, label="Feetech ID", word="ID", sim_word="servo id"),
    default_baud=1_000_000,             # the STS series' factory setting
    bauds=BAUDS,
    bus_keys=(BusKey("protocol", "sts", _protocol, "only Dynamixel and Feetech buses have a protocol"),),
    neutral_speed=_neutral_speed,
    silence_hint=_silence_hint,
    hold_frames=0.5,
    pulse_wait_s=0.0,
    models=MODELS,
    dynamics={m.name: _dynamics(m) for m in MODELS},
    sim_baud=1_000_000,
    sim_model=lambda protocol: "SCS0009" if protocol == "scs" else "STS3215",
    sim_id=1,
    doc=__doc__ or "",
)
