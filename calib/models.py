"""Servo model data: what each supported model can reach, in its bus's own units.

Units are the device's own (HARDWARE.md): Dynamixel position ticks, Maestro quarter-microseconds,
SSC-32 and PCA9685 microseconds. Hobby servos have no model number and no feedback; their position is a pulse
width, so the same hobby model has a range of 2000..10000 on a Maestro and 500..2500 on an SSC-32.

No-load speeds are the datasheet figures (ROBOTIS e-manual; hobby servo sellers' "s/60°" at 4.8 V,
taking the nominal 2000 µs of pulse = 180°), converted to device units per second. The jog steps
and range margins are what `animatronic calibrate` uses: small enough to approach a hard stop
gently, coarse enough to cross the range in a few dozen key presses.

`ServoDynamics` is what the shaping stage plans with (speed and acceleration it can follow, response
lag, deadband): the datasheet defaults are in `DYNAMICS` below, each number with where it comes
from; a robot file's `dynamics:` block overrides them per servo (`animatronic calibrate` measures
them where the servo reports its position). This table is the planner's only source: the simulator
(firmware_sim) keeps its own, independent physics, so that it tests the planner rather than
agreeing with it by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

BUS_KINDS: tuple[str, ...] = ("dynamixel", "maestro", "ssc32", "pca9685")

#: What one device unit is, per bus kind (used in messages and tables).
UNIT_NAMES: dict[str, str] = {"dynamixel": "ticks", "maestro": "quarter-µs", "ssc32": "µs", "pca9685": "µs"}


@dataclass(frozen=True)
class ServoModel:
    """One servo model on one kind of bus."""

    name: str
    kind: str                      # dynamixel | maestro | ssc32 | pca9685
    protocols: tuple[int, ...]     # Dynamixel protocol versions the project drives it with; () for hobby
    model_number: int              # what a ping reports (0: the device has none)
    units_min: int                 # lowest position the model can be commanded to
    units_max: int                 # highest
    no_load_speed: float           # device units per second
    jog_fine: int                  # calibrate: small arrow-key step, device units
    jog_coarse: int                # calibrate: large arrow-key step
    margin: int                    # calibrate: least safety margin inside a recorded range
    has_feedback: bool             # the servo reports its position (so it can be moved by hand)

    @property
    def unit_name(self) -> str:
        return UNIT_NAMES[self.kind]

    @property
    def dynamics(self) -> "ServoDynamics":
        """The datasheet dynamics of this model (what a robot file's `dynamics:` overrides)."""
        return DYNAMICS[(self.kind, self.name)]


@dataclass(frozen=True)
class ServoDynamics:
    """How a servo follows its goal, in its bus's device units (robot file `dynamics:`)."""

    speed: float      # device units/s it can move under load
    accel: float      # device units/s^2
    lag_s: float      # s from a goal being sent to the servo following it
    deadband: float   # device units: a smaller goal change does not move it

    KEYS = ("speed", "accel", "lag_s", "deadband")


def _rpm_to_ticks(rpm: float, ticks_per_rev: float) -> float:
    return rpm / 60.0 * ticks_per_rev


# Dynamixel: X series 4096 ticks per revolution; AX-12A 1024 units over 300 degrees.
_DYNAMIXEL = (
    ServoModel("XL330-M288-T", "dynamixel", (2,), 1200, 0, 4095, _rpm_to_ticks(103, 4096), 4, 40, 20, True),
    ServoModel("XL430-W250-T", "dynamixel", (2,), 1060, 0, 4095, _rpm_to_ticks(57, 4096), 4, 40, 20, True),
    ServoModel("XM430-W350-T", "dynamixel", (2,), 1020, 0, 4095, _rpm_to_ticks(46, 4096), 4, 40, 20, True),
    ServoModel("XM430-W210-T", "dynamixel", (2,), 1030, 0, 4095, _rpm_to_ticks(77, 4096), 4, 40, 20, True),
    ServoModel("AX-12A", "dynamixel", (1,), 12, 0, 1023, _rpm_to_ticks(59, 1024 * 360 / 300), 2, 20, 6, True),
)

# Hobby servos: (name, seconds per 60 degrees at 4.8 V). Pulse range 500..2500 µs on every controller.
# `hobby` and `hobby-fast` are the generic models the simulator (firmware_sim.hobby) knows.
_HOBBY = (("hobby", 0.12), ("hobby-fast", 0.06), ("SG90", 0.10), ("MG90S", 0.10), ("MG996R", 0.17))
_PULSE_MIN_US, _PULSE_MAX_US = 500, 2500
_US_PER_60_DEG = 2000 / 3.0


def _hobby(name: str, s_per_60: float, kind: str) -> ServoModel:
    scale = 4 if kind == "maestro" else 1          # Maestro counts quarter-microseconds
    speed_us = _US_PER_60_DEG / s_per_60
    return ServoModel(name, kind, (), 0, _PULSE_MIN_US * scale, _PULSE_MAX_US * scale, speed_us * scale,
                      jog_fine=5 * scale, jog_coarse=50 * scale, margin=10 * scale,
                      # A Maestro reports only the pulse it is sending, an SSC-32 and a PCA9685
                      # likewise: no feedback.
                      has_feedback=False)


MODELS: dict[tuple[str, str], ServoModel] = {(m.kind, m.name): m for m in _DYNAMIXEL}
for _kind in ("maestro", "ssc32", "pca9685"):
    for _name, _s in _HOBBY:
        MODELS[(_kind, _name)] = _hobby(_name, _s, _kind)


# ---- dynamics (the planner's table) -------------------------------------------------------------
#: Under load a servo is slower than its no-load datasheet speed: the lips' and jaw's springs and
#: the supply sagging under several stalled motors. 85 % is the usual derating for small geared
#: servos (and leaves the planner a margin); `calibrate` measures the real figure on Dynamixels.
LOAD_DERATING = 0.85
#: No datasheet gives an acceleration. Small geared servos reach their speed within a few tens of
#: milliseconds (mechanical time constant of the motor with the gearbox's reflected inertia):
#: Dynamixel X ~50 ms from rest to full speed without a profile (the motor's own ~15-20 ms, from
#: stall torque over the gearbox's reflected rotor inertia, slowed by the linkage and the position
#: loop), hobby servos (lighter gear trains, bang-bang drive) ~30 ms. Estimates on the slow side,
#: so the plan stays followable.
RISE_S = {"dynamixel": 0.050, "hobby": 0.030}
#: Response lag (s) from a goal reaching the servo to the horn following it, before the motion
#: limits above: Dynamixel X: the 1 ms control loop plus the PID's rise (a few ms at the factory
#: gains); AX-12A: a slower loop and a softer compliance slope. A hobby servo: its amplifier
#: reacting to a new pulse width (the pulse itself reaches it at the controller's pace, which the
#: shaping stage's controller model adds: animatronic/shaping/plant.py). Estimates; `calibrate`
#: measures Dynamixels.
LAG_S = {"XL330-M288-T": 0.004, "XL430-W250-T": 0.004, "XM430-W350-T": 0.004, "XM430-W210-T": 0.004,
         "AX-12A": 0.008, "hobby": 0.003}
#: Deadband: Dynamixel X hold their goal to about a tick (e-manual: Moving Threshold default 10
#: is for the Moving flag, the position loop itself settles within 1-2 ticks); AX-12A's compliance
#: margin default is 1 unit. Hobby servos: the datasheets' "dead band width" (SG90 10 µs, MG90S and
#: MG996R 5 µs; the generic `hobby` 5 µs, `hobby-fast` a digital servo's 2 µs), in device units.
DEADBAND_DYNAMIXEL = {"XL330-M288-T": 1.0, "XL430-W250-T": 1.0, "XM430-W350-T": 1.0, "XM430-W210-T": 1.0,
                      "AX-12A": 1.0}
DEADBAND_HOBBY_US = {"hobby": 5.0, "hobby-fast": 2.0, "SG90": 10.0, "MG90S": 5.0, "MG996R": 5.0}


def _datasheet_dynamics(m: ServoModel) -> ServoDynamics:
    speed = m.no_load_speed * LOAD_DERATING
    if m.kind == "dynamixel":
        return ServoDynamics(speed=speed, accel=speed / RISE_S["dynamixel"], lag_s=LAG_S[m.name],
                             deadband=DEADBAND_DYNAMIXEL[m.name])
    scale = 4 if m.kind == "maestro" else 1
    return ServoDynamics(speed=speed, accel=speed / RISE_S["hobby"], lag_s=LAG_S["hobby"],
                         deadband=DEADBAND_HOBBY_US[m.name] * scale)


DYNAMICS: dict[tuple[str, str], ServoDynamics] = {key: _datasheet_dynamics(m) for key, m in MODELS.items()}


def models_for(kind: str) -> tuple[str, ...]:
    """The model names a bus kind accepts, in a stable order (for error messages)."""
    return tuple(name for (k, name) in MODELS if k == kind)


def lookup(kind: str, name: str) -> ServoModel | None:
    """The model `name` on a bus of `kind`, or None when that combination is not supported."""
    return MODELS.get((kind, name))


def by_model_number(number: int) -> str | None:
    """The Dynamixel model name a ping's model number stands for."""
    for m in _DYNAMIXEL:
        if m.model_number == number:
            return m.name
    return None
