"""Feetech control tables, as data: one dict per protocol family, `{name: Item}`, and per-model facts.

Sources (docs/hardware.md, "Feetech bus servos", repeats what the project relies on): the memory
tables of Feetech's own libraries for the STS/SMS (`SMS_STS`) and SCS (`SCSCL`) series and a
transcription of Feetech's "Magnetic Encoder STS Servo - Memory Table". Addresses below 40 are
EEPROM: a write there takes effect at once but is kept across a power cycle only while Lock is 0
(Feetech's "unlock, write, lock" sequence for saving an ID). `sign` is the bit that carries the
sign of a sign-magnitude value (never two's complement); `None` for an unsigned item.

The model facts (`ModelInfo`) sit beside the tables, so a new model is one more entry here and no
code. Speeds and timings are the sellers' datasheet figures; where Feetech's documents disagree
(the speed unit depends on the Phase register's bit 2), the factory setting read from real STS3215
units is used: 1 speed unit = 1 step/s (0.0146 rpm), 0 = as fast as the motor goes.
"""

from __future__ import annotations

from dataclasses import dataclass

from firmware_sim.control_tables import Item

#: The first RAM address (Torque_Enable) on both families.
EEPROM_END = 40

# STS / SMS (magnetic encoder, 4096 steps a turn); 16-bit values little-endian on the wire.
_STS: dict[str, Item] = {
    "Firmware_Major": Item(0, 1, "R", 3),
    "Firmware_Minor": Item(1, 1, "R", 10),
    "Endian": Item(2, 1, "R", 0),                         # 0: little-endian (JUXI reads 0 on STS)
    "Model_Number": Item(3, 2, "R", 0),                   # filled per model, as two stored bytes
    "ID": Item(5, 1, "RW", 1, 0, 253),
    "Baud_Rate": Item(6, 1, "RW", 0, 0, 7),
    "Return_Delay_Time": Item(7, 1, "RW", 250, 0, 254),   # 2 us units; factory 250 = 500 us
    "Response_Status_Level": Item(8, 1, "RW", 1, 0, 1),
    "Min_Position_Limit": Item(9, 2, "RW", 0, 0, 4095),
    "Max_Position_Limit": Item(11, 2, "RW", 4095, 0, 4095),
    "Max_Temperature_Limit": Item(13, 1, "RW", 70, 0, 100),
    "Max_Voltage_Limit": Item(14, 1, "RW", 140, 0, 254),
    "Min_Voltage_Limit": Item(15, 1, "RW", 40, 0, 254),
    "Max_Torque_Limit": Item(16, 2, "RW", 1000, 0, 1000),
    "Phase": Item(18, 1, "RW", 12, 0, 254),               # bit 2: speed unit 1 step/s (factory)
    "Homing_Offset": Item(31, 2, "RW", 0, -2047, 2047, sign=11),
    "Operating_Mode": Item(33, 1, "RW", 0, 0, 3),
    "Torque_Enable": Item(40, 1, "RW", 0, 0, 128),        # 128: call the present position 2048
    "Acceleration": Item(41, 1, "RW", 0, 0, 254),         # 100 steps/s^2 units; 0: no ramp
    "Goal_Position": Item(42, 2, "RW", 0, -32767, 32767, sign=15),
    "Goal_Time": Item(44, 2, "RW", 0, 0, 32767),
    "Goal_Velocity": Item(46, 2, "RW", 0, -32767, 32767, sign=15),
    "Torque_Limit": Item(48, 2, "RW", 1000, 0, 1000),
    "Lock": Item(55, 1, "RW", 1, 0, 1),
    "Present_Position": Item(56, 2, "R", 0, sign=15),
    "Present_Velocity": Item(58, 2, "R", 0, sign=15),
    "Present_Load": Item(60, 2, "R", 0, sign=10),         # per mille of the drive voltage
    "Present_Voltage": Item(62, 1, "R", 74),              # 0.1 V
    "Present_Temperature": Item(63, 1, "R", 30),          # deg C
    "Status": Item(65, 1, "R", 0),                        # the status packets' error bits
    "Moving": Item(66, 1, "R", 0),
    "Present_Current": Item(69, 2, "R", 0, sign=15),      # 6.5 mA units
    "Maximum_Acceleration": Item(85, 1, "RW", 254, 0, 254),
}

# SCS (potentiometer, 1024 steps over 300 degrees); 16-bit values big-endian on the wire. No
# Homing_Offset, Operating_Mode, Acceleration or Torque_Limit; Lock sits at 48, not 55.
_SCS: dict[str, Item] = {
    "Firmware_Major": Item(0, 1, "R", 1),
    "Firmware_Minor": Item(1, 1, "R", 0),
    "Model_Number": Item(3, 2, "R", 0),
    "ID": Item(5, 1, "RW", 1, 0, 253),
    "Baud_Rate": Item(6, 1, "RW", 0, 0, 7),
    "Return_Delay_Time": Item(7, 1, "RW", 250, 0, 254),
    "Response_Status_Level": Item(8, 1, "RW", 1, 0, 1),
    "Min_Position_Limit": Item(9, 2, "RW", 0, 0, 1023),
    "Max_Position_Limit": Item(11, 2, "RW", 1023, 0, 1023),
    "Max_Temperature_Limit": Item(13, 1, "RW", 70, 0, 100),
    "Max_Voltage_Limit": Item(14, 1, "RW", 90, 0, 254),
    "Min_Voltage_Limit": Item(15, 1, "RW", 40, 0, 254),
    "Max_Torque_Limit": Item(16, 2, "RW", 1000, 0, 1000),
    "Phase": Item(18, 1, "RW", 0, 0, 254),
    "Torque_Enable": Item(40, 1, "RW", 0, 0, 1),
    "Goal_Position": Item(42, 2, "RW", 0, 0, 1023),
    "Goal_Time": Item(44, 2, "RW", 0, 0, 32767),
    "Goal_Velocity": Item(46, 2, "RW", 0, 0, 32767),
    "Lock": Item(48, 1, "RW", 1, 0, 1),
    "Present_Position": Item(56, 2, "R", 0),
    "Present_Velocity": Item(58, 2, "R", 0, sign=15),
    "Present_Load": Item(60, 2, "R", 0, sign=10),
    "Present_Voltage": Item(62, 1, "R", 50),
    "Present_Temperature": Item(63, 1, "R", 30),
    "Status": Item(65, 1, "R", 0),
    "Moving": Item(66, 1, "R", 0),
    "Present_Current": Item(69, 2, "R", 0, sign=15),
}

TABLES: dict[str, dict[str, Item]] = {"sts": _STS, "scs": _SCS}

#: Status error bits (the ERR byte of every status packet, and the Status register).
ERROR_BITS = {"voltage": 0x01, "angle": 0x02, "overheat": 0x04, "current": 0x08, "overload": 0x20}
#: What the firmware's protection does on each: these cut the torque (the factory unloading
#: conditions: overheat, current, overload); voltage and the angle sensor are only reported.
UNLOADING = ("overheat", "current", "overload")

#: Baud_Rate register value -> baud, the official table (index 5-7 are 76800, 57600, 38400).
BAUD_CODES = {0: 1_000_000, 1: 500_000, 2: 250_000, 3: 128_000, 4: 115_200, 5: 76_800,
              6: 57_600, 7: 38_400}


@dataclass(frozen=True)
class ModelInfo:
    """What the motion model and the protocol layer need to know about a model besides its table."""

    protocol: str                 # "sts" (little-endian) or "scs" (big-endian)
    model_bytes: tuple[int, int]  # addresses 3 and 4 as stored
    ticks_per_rev: float
    position_max: int
    no_load_rpm: float            # at the nominal supply voltage
    speed_unit_ticks_s: float     # one Goal_Velocity unit
    max_accel_ticks_s2: float     # what the motor manages with Acceleration 0 (inertia-limited)
    deadband: int                 # position error the controller leaves alone, in ticks
    supply_dv: int                # Present_Voltage at the nominal supply, 0.1 V

    @property
    def big_endian(self) -> bool:
        return self.protocol == "scs"


# Datasheet speeds: STS3215 0.222 s/60 deg at 7.4 V (45 rpm); STS3032 0.09 s/60 deg at 6 V;
# STS3250 0.133 s/60 deg at 12 V; SCS0009 0.1 s/60 deg at 6 V. Model numbers: STS3215 777
# (bytes 09 03), STS3250 2825 (09 0B), SCS0009 1284 (05 04, big-endian); STS3032 09 02 (521),
# as Feetech's own tool shows it (unverified on a unit).
MODELS: dict[str, ModelInfo] = {
    "STS3215": ModelInfo("sts", (0x09, 0x03), 4096, 4095, 60 / 0.222 / 6, 1.0, 60_000.0, 1, 74),
    "STS3032": ModelInfo("sts", (0x09, 0x02), 4096, 4095, 60 / 0.09 / 6, 1.0, 80_000.0, 1, 60),
    "STS3250": ModelInfo("sts", (0x09, 0x0B), 4096, 4095, 60 / 0.133 / 6, 1.0, 50_000.0, 1, 120),
    "SCS0009": ModelInfo("scs", (0x05, 0x04), 1024 * 360 / 300, 1023, 60 / 0.1 / 6,
                         0.059 * 1024 * 360 / 300 / 60, 20_000.0, 1, 60),
}


def baud_code(baud: int) -> int | None:
    """The Baud_Rate register value that selects `baud`, or None."""
    for code, rate in BAUD_CODES.items():
        if rate == baud:
            return code
    return None
