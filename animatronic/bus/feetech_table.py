"""The Feetech facts the driver uses: control-table addresses, byte order, sign bits, error bits.

One `ControlTable` per protocol family (docs/hardware.md, "Feetech bus servos"): STS/SMS store
16-bit values little-endian and have SYNC_READ; SCS stores them big-endian, has no SYNC_READ, and
keeps its EEPROM Lock at 48 instead of 55. Signed values are sign-magnitude (bit 15 for positions
and speeds), never two's complement.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ControlTable:
    """The addresses of the items the driver touches, and how values are laid out, per family."""

    big_endian: bool
    has_sync_read: bool
    model_number: int = 3
    return_delay: int = 7
    min_position_limit: int = 9     # then Max_Position_Limit at 11
    torque_enable: int = 40
    acceleration: int | None = 41   # 100 steps/s^2 per unit, 0 = no ramp (STS only)
    goal_position: int = 42
    goal_velocity: int = 46
    lock: int = 55
    present_position: int = 56
    status: int = 65
    #: position steps per second for one Goal_Velocity unit (the factory Phase setting)
    steps_per_speed_unit: float = 1.0


STS = ControlTable(big_endian=False, has_sync_read=True)
# SCS: 0.059 rpm per unit over 1024 steps per 300 degrees.
SCS = ControlTable(big_endian=True, has_sync_read=False, acceleration=None, lock=48,
                   steps_per_speed_unit=0.059 * 1024 * 360 / 300 / 60)
TABLES = {"sts": STS, "scs": SCS}

#: Status-packet ERR bits (and the Status register), as Feetech's own SDK names them.
ERROR_BITS = {0x01: "input voltage error", 0x02: "angle sensor error", 0x04: "overheating",
              0x08: "overcurrent", 0x20: "overload"}
ERROR_MASK = sum(ERROR_BITS)

#: Baud_Rate register index -> baud (Feetech's table; LeRobot's differs for 5-7).
BAUD_CODES = {0: 1_000_000, 1: 500_000, 2: 250_000, 3: 128_000, 4: 115_200, 5: 76_800,
              6: 57_600, 7: 38_400}
#: What feetech-servo-sdk's PortHandler opens (76800 is a servo baud it refuses).
SDK_BAUDS = (4800, 9600, 14400, 19200, 38400, 57600, 115200, 128000, 250000, 500000, 1000000)


def describe_error(bits: int) -> str:
    names = [name for bit, name in ERROR_BITS.items() if bits & bit]
    return ", ".join(names) or f"hardware error 0x{bits:02X}"


def to_bytes(value: int, table: ControlTable, sign_bit: int | None = 15) -> list[int]:
    """A 16-bit value as the servo stores it: sign-magnitude, in the family's byte order."""
    raw = int(value)
    if raw < 0:
        raw = (-raw) | (1 << sign_bit) if sign_bit is not None else raw & 0xFFFF
    raw &= 0xFFFF
    lo, hi = raw & 0xFF, raw >> 8
    return [hi, lo] if table.big_endian else [lo, hi]


def from_bytes(data, table: ControlTable, sign_bit: int | None = 15) -> int:
    """A 16-bit value the servo sent (two bytes in the family's order)."""
    a, b = int(data[0]), int(data[1])
    raw = (a << 8 | b) if table.big_endian else (b << 8 | a)
    if sign_bit is not None and raw & (1 << sign_bit):
        return -(raw & ~(1 << sign_bit))
    return raw
