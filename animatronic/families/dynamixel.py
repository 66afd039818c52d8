"""ROBOTIS Dynamixel: X series over Protocol 2.0, AX-12A over Protocol 1.0 (docs/hardware.md).

Positions are ticks (4096 per revolution on the X series, 1024 over 300 degrees on the AX-12A).
The controller is the servo itself: a goal is taken at once and held until the next frame, on
average half a frame late against the straight line through the goals.
"""

from __future__ import annotations

from typing import Any

from animatronic.families.hobby import LOAD_DERATING
from animatronic.families.record import BusKey, Family, IdRange, ServoDynamics, ServoModel


def _rpm_to_ticks(rpm: float, ticks_per_rev: float) -> float:
    return rpm / 60.0 * ticks_per_rev


# No-load speeds: the ROBOTIS e-manual's figures. Jog steps and margins: what `calibrate` uses,
# small enough to approach a hard stop gently, coarse enough to cross the range in a few dozen
# key presses.
MODELS = (
    ServoModel("XL330-M288-T", "dynamixel", (2,), 1200, 0, 4095, _rpm_to_ticks(103, 4096), 4, 40, 20, True),
    ServoModel("XL430-W250-T", "dynamixel", (2,), 1060, 0, 4095, _rpm_to_ticks(57, 4096), 4, 40, 20, True),
    ServoModel("XM430-W350-T", "dynamixel", (2,), 1020, 0, 4095, _rpm_to_ticks(46, 4096), 4, 40, 20, True),
    ServoModel("XM430-W210-T", "dynamixel", (2,), 1030, 0, 4095, _rpm_to_ticks(77, 4096), 4, 40, 20, True),
    ServoModel("AX-12A", "dynamixel", (1,), 12, 0, 1023, _rpm_to_ticks(59, 1024 * 360 / 300), 2, 20, 6, True),
)

#: No datasheet gives an acceleration: a Dynamixel X reaches its speed ~50 ms from rest without a
#: profile (the motor's own ~15-20 ms, from stall torque over the gearbox's reflected rotor
#: inertia, slowed by the linkage and the position loop). An estimate on the slow side.
RISE_S = 0.050
#: Response lag (s) from a goal reaching the servo to the horn following it: X series: the 1 ms
#: control loop plus the PID's rise (a few ms at the factory gains); AX-12A: a slower loop and a
#: softer compliance slope. Estimates; `calibrate` measures them.
LAG_S = {"XL330-M288-T": 0.004, "XL430-W250-T": 0.004, "XM430-W350-T": 0.004, "XM430-W210-T": 0.004,
         "AX-12A": 0.008}
#: Deadband: the X series hold their goal to about a tick (the position loop settles within 1-2
#: ticks; Moving Threshold is for the Moving flag only); the AX-12A's compliance margin default is 1.
DEADBAND = {"XL330-M288-T": 1.0, "XL430-W250-T": 1.0, "XM430-W350-T": 1.0, "XM430-W210-T": 1.0,
            "AX-12A": 1.0}


def _dynamics(m: ServoModel) -> ServoDynamics:
    speed = m.no_load_speed * LOAD_DERATING
    return ServoDynamics(speed=speed, accel=speed / RISE_S, lag_s=LAG_S[m.name], deadband=DEADBAND[m.name])


#: dynamixel-sdk's PortHandler.setBaudRate accepts only these (its source; docs/hardware.md).
BAUDS = (9600, 19200, 38400, 57600, 115200, 230400, 460800, 500000, 576000, 921600,
         1000000, 1152000, 2000000, 2500000, 3000000, 3500000, 4000000)


def _protocol(value: Any) -> int:
    if value not in (1, 2) or isinstance(value, bool) or float(value) != int(value):
        raise ValueError(f"must be 1 or 2, not {value!r}")
    return int(value)


def _neutral_speed(bus: Any) -> float:
    # ~35 deg/s on both: 400 ticks/s of 4096 per turn, 120 units/s of 1228.8 per turn (AX-12A).
    return 120.0 if bus.protocol == 1 else 400.0


def _silence_hint(bus: Any) -> str:
    tried = bus.protocol or 2
    return (f"; tried Dynamixel protocol {tried} at {bus.baud} baud: servos set to protocol {3 - tried} "
            f"(bus.protocol) or to a different baud (bus.baud) do not answer")


FAMILY = Family(
    name="dynamixel",
    title="Dynamixel",
    unit="ticks",
    driver="animatronic.bus.dynamixel:DynamixelBus",
    firmware="firmware_sim.dynamixel:DynamixelFirmware",
    ids=IdRange(0, 252, label="Dynamixel ID", word="ID", sim_word="servo id"),
    default_baud=57600,                 # the X series' factory setting
    bauds=BAUDS,
    bus_keys=(BusKey("protocol", 2, _protocol, "only Dynamixel buses have a protocol version"),),
    neutral_speed=_neutral_speed,
    silence_hint=_silence_hint,
    hold_frames=0.5,
    pulse_wait_s=0.0,
    models=MODELS,
    dynamics={m.name: _dynamics(m) for m in MODELS},
    sim_baud=1_000_000,
    sim_model=lambda protocol: "AX-12A" if protocol == 1 else "XL330-M288-T",
    sim_id=1,
    doc=__doc__ or "",
)
