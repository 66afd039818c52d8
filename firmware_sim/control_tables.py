"""Dynamixel control tables, as data: one dict per model, `{name: (address, size, access, default[, lo, hi])}`.

Sources: the ROBOTIS e-manual control-table pages of XL330-M288-T, XL430-W250-T, XM430-W350-T (and
W210-T, the model of the e-manual's worked examples) and
AX-12A (docs/hardware.md repeats the addresses the project relies on). `access` is "R" or
"RW"; items below `eeprom_end` (64 on the X series, 24 on the AX-12A) are EEPROM, which the X series
refuses to write while Torque Enable is 1. `lo`/`hi` bound what a WRITE may store (data range
error outside); `None` for a bound means "the position limits" where that applies (Goal Position).
Defaults marked "per bus" (ID, Baud Rate) are filled in when the simulator builds a servo.

The physical facts the motion model needs (`ModelInfo`) sit beside the tables so a new model is
one more entry here and no code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple


class Item(NamedTuple):
    """One control-table item: where it is, how wide, who may write it, its default and range,
    and for a sign-magnitude value (Feetech's) the bit that holds the sign (None: unsigned or, on
    Dynamixel, two's complement)."""
    address: int
    size: int
    access: str          # "R" or "RW"
    default: int
    lo: int | None = None
    hi: int | None = None
    sign: int | None = None


# The X series shares one layout (e-manual; docs/hardware.md); the models differ in defaults and a few items.
def _x_series(model_number: int, *, temp_limit: int, max_volt: int, min_volt: int, velocity_limit: int,
              current_limit: int | None, shutdown: int, p_gain: int, i_gain: int, d_gain: int,
              vel_p: int, vel_i: int, baud_default: int, supply_dv: int) -> dict[str, tuple]:
    table: dict[str, tuple] = {
        "Model Number": (0, 2, "R", model_number),
        "Model Information": (2, 4, "R", 0),
        "Firmware Version": (6, 1, "R", 38),       # 0x26, as in the e-manual's ping example
        "ID": (7, 1, "RW", 1, 0, 252),
        "Baud Rate": (8, 1, "RW", baud_default, 0, 7),
        "Return Delay Time": (9, 1, "RW", 250, 0, 254),
        "Drive Mode": (10, 1, "RW", 0, 0, 13),
        "Operating Mode": (11, 1, "RW", 3, 0, 16),
        "Secondary(Shadow) ID": (12, 1, "RW", 255, 0, 255),
        "Protocol Type": (13, 1, "RW", 2, 1, 2),
        "Homing Offset": (20, 4, "RW", 0, -1044479, 1044479),
        "Moving Threshold": (24, 4, "RW", 10, 0, 1023),
        "Temperature Limit": (31, 1, "RW", temp_limit, 0, 100),
        "Max Voltage Limit": (32, 2, "RW", max_volt, min_volt, max_volt),
        "Min Voltage Limit": (34, 2, "RW", min_volt, min_volt, max_volt),
        "PWM Limit": (36, 2, "RW", 885, 0, 885),
        "Velocity Limit": (44, 4, "RW", velocity_limit, 0, 2047),
        "Max Position Limit": (48, 4, "RW", 4095, 0, 4095),
        "Min Position Limit": (52, 4, "RW", 0, 0, 4095),
        "Startup Configuration": (60, 1, "RW", 0, 0, 3),
        "Shutdown": (63, 1, "RW", shutdown, 0, 255),
        "Torque Enable": (64, 1, "RW", 0, 0, 1),
        "LED": (65, 1, "RW", 0, 0, 1),
        "Status Return Level": (68, 1, "RW", 2, 0, 2),
        "Registered Instruction": (69, 1, "R", 0),
        "Hardware Error Status": (70, 1, "R", 0),
        "Velocity I Gain": (76, 2, "RW", vel_i, 0, 16383),
        "Velocity P Gain": (78, 2, "RW", vel_p, 0, 16383),
        "Position D Gain": (80, 2, "RW", d_gain, 0, 16383),
        "Position I Gain": (82, 2, "RW", i_gain, 0, 16383),
        "Position P Gain": (84, 2, "RW", p_gain, 0, 16383),
        "Feedforward 2nd Gain": (88, 2, "RW", 0, 0, 16383),
        "Feedforward 1st Gain": (90, 2, "RW", 0, 0, 16383),
        "Bus Watchdog": (98, 1, "RW", 0, 0, 127),
        "Goal PWM": (100, 2, "RW", 885, -885, 885),
        "Goal Velocity": (104, 4, "RW", 0, -velocity_limit, velocity_limit),
        "Profile Acceleration": (108, 4, "RW", 0, 0, 32767),
        "Profile Velocity": (112, 4, "RW", 0, 0, 32767),
        "Goal Position": (116, 4, "RW", 0, None, None),
        "Realtime Tick": (120, 2, "R", 0),
        "Moving": (122, 1, "R", 0),
        "Moving Status": (123, 1, "R", 0),
        "Present PWM": (124, 2, "R", 0),
        "Present Current": (126, 2, "R", 0),
        "Present Velocity": (128, 4, "R", 0),
        "Present Position": (132, 4, "R", 0),
        "Velocity Trajectory": (136, 4, "R", 0),
        "Position Trajectory": (140, 4, "R", 0),
        "Present Input Voltage": (144, 2, "R", supply_dv),
        "Present Temperature": (146, 1, "R", 30),
    }
    if current_limit is not None:
        table["Current Limit"] = (38, 2, "RW", current_limit, 0, current_limit)
        table["Goal Current"] = (102, 2, "RW", 0, -current_limit, current_limit)
    else:
        # XL430 has no current sensor: address 126 is Present Load (0.1 % units) instead.
        table["Present Load"] = table.pop("Present Current")
    return table


CONTROL_TABLES: dict[str, dict[str, tuple]] = {
    "XL330-M288-T": _x_series(1200, temp_limit=70, max_volt=70, min_volt=35, velocity_limit=445,
                              current_limit=1750, shutdown=53, p_gain=400, i_gain=0, d_gain=0,
                              vel_p=180, vel_i=1600, baud_default=1, supply_dv=50),
    "XL430-W250-T": _x_series(1060, temp_limit=72, max_volt=140, min_volt=60, velocity_limit=265,
                              current_limit=None, shutdown=52, p_gain=640, i_gain=0, d_gain=4000,
                              vel_p=100, vel_i=1000, baud_default=1, supply_dv=111),
    "XM430-W350-T": _x_series(1020, temp_limit=80, max_volt=160, min_volt=95, velocity_limit=200,
                              current_limit=1193, shutdown=52, p_gain=800, i_gain=0, d_gain=0,
                              vel_p=100, vel_i=1920, baud_default=1, supply_dv=120),
    "XM430-W210-T": _x_series(1030, temp_limit=80, max_volt=160, min_volt=95, velocity_limit=330,
                              current_limit=1193, shutdown=52, p_gain=800, i_gain=0, d_gain=0,
                              vel_p=100, vel_i=1920, baud_default=1, supply_dv=120),
    # Protocol 1.0; positions 0-1023 over 300 degrees; Moving Speed 0 = as fast as the motor goes.
    "AX-12A": {
        "Model Number": (0, 2, "R", 12),
        "Firmware Version": (2, 1, "R", 24),
        "ID": (3, 1, "RW", 1, 0, 253),
        "Baud Rate": (4, 1, "RW", 1, 0, 254),
        "Return Delay Time": (5, 1, "RW", 250, 0, 254),
        "CW Angle Limit": (6, 2, "RW", 0, 0, 1023),
        "CCW Angle Limit": (8, 2, "RW", 1023, 0, 1023),
        "Temperature Limit": (11, 1, "RW", 70, 0, 150),
        "Min Voltage Limit": (12, 1, "RW", 60, 50, 250),
        "Max Voltage Limit": (13, 1, "RW", 140, 50, 250),
        "Max Torque": (14, 2, "RW", 1023, 0, 1023),
        "Status Return Level": (16, 1, "RW", 2, 0, 2),
        "Alarm LED": (17, 1, "RW", 36, 0, 127),
        "Shutdown": (18, 1, "RW", 36, 0, 127),
        "Torque Enable": (24, 1, "RW", 0, 0, 1),
        "LED": (25, 1, "RW", 0, 0, 1),
        "CW Compliance Margin": (26, 1, "RW", 1, 0, 255),
        "CCW Compliance Margin": (27, 1, "RW", 1, 0, 255),
        "CW Compliance Slope": (28, 1, "RW", 32, 0, 254),
        "CCW Compliance Slope": (29, 1, "RW", 32, 0, 254),
        "Goal Position": (30, 2, "RW", 512, 0, 1023),
        "Moving Speed": (32, 2, "RW", 0, 0, 2047),
        "Torque Limit": (34, 2, "RW", 1023, 0, 1023),
        "Present Position": (36, 2, "R", 0),
        "Present Speed": (38, 2, "R", 0),
        "Present Load": (40, 2, "R", 0),
        "Present Voltage": (42, 1, "R", 120),
        "Present Temperature": (43, 1, "R", 30),
        "Registered": (44, 1, "R", 0),
        "Moving": (46, 1, "R", 0),
        "Lock": (47, 1, "RW", 0, 0, 1),
        "Punch": (48, 2, "RW", 32, 0, 1023),
    },
}


@dataclass(frozen=True)
class ModelInfo:
    """What the motion model and the protocol layer need to know about a model besides its table."""

    protocol: int                 # 1 or 2
    ticks_per_rev: float          # position units per revolution
    position_max: int             # highest position value (0 is the lowest)
    no_load_rpm: float            # at the nominal supply voltage
    velocity_unit_rpm: float      # Profile Velocity (X) / Moving Speed (AX) unit
    accel_unit_rpm2: float        # Profile Acceleration unit (X); 0 where the model has none
    max_accel_ticks_s2: float     # what the motor manages with no profile (inertia-limited)
    eeprom_end: int               # first RAM address
    baud_codes: dict[int, int]    # Baud Rate register value -> baud
    deadband: int                 # position error the controller leaves alone, in ticks


_X_BAUDS = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000, 6: 4_000_000,
            7: 4_500_000}
# AX-12A: baud = 2 000 000 / (value + 1); the values the SDK can open are listed.
_AX_BAUDS = {1: 1_000_000, 3: 500_000, 4: 400_000, 7: 250_000, 9: 200_000, 16: 117_647, 34: 57_142,
             103: 19_230, 207: 9_615}

MODELS: dict[str, ModelInfo] = {
    "XL330-M288-T": ModelInfo(2, 4096, 4095, 103.0, 0.229, 214.577, 150_000.0, 64, _X_BAUDS, 1),
    "XL430-W250-T": ModelInfo(2, 4096, 4095, 57.0, 0.229, 214.577, 100_000.0, 64, _X_BAUDS, 1),
    "XM430-W210-T": ModelInfo(2, 4096, 4095, 77.0, 0.229, 214.577, 100_000.0, 64, _X_BAUDS, 1),
    "XM430-W350-T": ModelInfo(2, 4096, 4095, 46.0, 0.229, 214.577, 100_000.0, 64, _X_BAUDS, 1),
    "AX-12A": ModelInfo(1, 1024 * 360 / 300, 1023, 59.0, 0.111, 0.0, 30_000.0, 24, _AX_BAUDS, 1),
}


def items(model: str) -> dict[str, Item]:
    """The control table of `model` as `Item`s; KeyError for an unknown model."""
    return {name: Item(*row) for name, row in CONTROL_TABLES[model].items()}


def baud_code(model: str, baud: int) -> int | None:
    """The Baud Rate register value that selects `baud` on `model`, or None if it cannot."""
    for code, rate in MODELS[model].baud_codes.items():
        if rate == baud or (MODELS[model].protocol == 1 and abs(rate - baud) / baud < 0.03):
            return code
    return None
